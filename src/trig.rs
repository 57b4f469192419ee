//! The trigonometry of a configuration, computed once and shared by every generated function.

use nalgebra::Vector3;
use wide::f64x4;

/// `s[k] = sin(q[k])`, `c[k] = cos(q[k])`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    /// sin(q1), sin(q2), sin(q3).
    pub s: [f64; 3],
    /// cos(q1), cos(q2), cos(q3).
    pub c: [f64; 3],
}

impl Trig {
    /// All three sine/cosine pairs in one 4-lane vector evaluation.
    #[inline]
    pub fn new(q: &Vector3<f64>) -> Self {
        let (s, c) = f64x4::new([q[0], q[1], q[2], 0.0]).sin_cos();
        let (s, c) = (s.to_array(), c.to_array());
        Self {
            s: [s[0], s[1], s[2]],
            c: [c[0], c[1], c[2]],
        }
    }

    /// `Trig::new(q)` (bit for bit) with a shorter critical path when every `|qᵢ| < 0.78`: for
    /// such angles the range reduction of `wide`'s `sin_cos` is the identity (`round(|q|·2/π) =
    /// 0`), so the same polynomials are evaluated directly on the signed angles (`sin` is odd, so
    /// this equals `wide`'s sign flip of `sin |q|`). Otherwise `Trig::new`.
    #[inline(always)]
    #[allow(clippy::excessive_precision)] // `wide`'s literals, verbatim
    pub fn new_low_latency(q: &Vector3<f64>) -> Self {
        const LIMIT: f64 = 0.78; // < π/4
        if !(q[0].abs() < LIMIT && q[1].abs() < LIMIT && q[2].abs() < LIMIT) {
            return Self::new(q);
        }
        let x = f64x4::new([q[0], q[1], q[2], 0.0]);
        let x2 = x * x;
        // `wide::polynomial_5!` (Estrin) with the Cephes coefficients of `f64x4::sin_cos`.
        #[inline(always)]
        fn poly5(x: f64x4, c: [f64; 6]) -> f64x4 {
            let c = c.map(f64x4::splat);
            let x2 = x * x;
            let x4 = x2 * x2;
            c[3].mul_add(x, c[2])
                .mul_add(x2, c[5].mul_add(x, c[4]).mul_add(x4, c[1].mul_add(x, c[0])))
        }
        let ps = poly5(
            x2,
            [
                -1.66666666666666307295E-1,
                8.33333333332211858878E-3,
                -1.98412698295895385996E-4,
                2.75573136213857245213E-6,
                -2.50507477628578072866E-8,
                1.58962301576546568060E-10,
            ],
        );
        let pc = poly5(
            x2,
            [
                4.16666666666665929218E-2,
                -1.38888888888730564116E-3,
                2.48015872888517045348E-5,
                -2.75573141792967388112E-7,
                2.08757008419747316778E-9,
                -1.13585365213876817300E-11,
            ],
        );
        let s = (x * x2).mul_add(ps, x).to_array();
        let c = (x2 * x2)
            .mul_add(pc, x2.mul_neg_add(f64x4::splat(0.5), f64x4::splat(1.0)))
            .to_array();
        Self {
            s: [s[0], s[1], s[2]],
            c: [c[0], c[1], c[2]],
        }
    }

    /// The same through the scalar libm calls, for reference and tests.
    pub fn scalar(q: &Vector3<f64>) -> Self {
        let [(s0, c0), (s1, c1), (s2, c2)] = [q[0].sin_cos(), q[1].sin_cos(), q[2].sin_cos()];
        Self {
            s: [s0, s1, s2],
            c: [c0, c1, c2],
        }
    }

    /// Trigonometry of the relabelled configuration (q2, q1, q3) of eqs 19–21.
    #[inline]
    pub fn relabelled(&self) -> Self {
        Self {
            s: [self.s[1], self.s[0], self.s[2]],
            c: [self.c[1], self.c[0], self.c[2]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_sin_cos_matches_libm() {
        let mut worst: f64 = 0.0;
        for i in 0..20_000 {
            let x = -20.0 + 40.0 * (i as f64) / 20_000.0;
            let q = Vector3::new(x, -0.7 * x, 0.3 * x + 0.1);
            let (a, b) = (Trig::new(&q), Trig::scalar(&q));
            for k in 0..3 {
                worst = worst
                    .max((a.s[k] - b.s[k]).abs())
                    .max((a.c[k] - b.c[k]).abs());
            }
        }
        assert!(worst < 4.0 * f64::EPSILON, "max deviation {worst:e}");
    }

    #[test]
    fn low_latency_trig_is_bit_identical_to_trig_new() {
        let mut worst = 0usize;
        for i in 0..20_001 {
            let a = -0.9 + 1.8 * (i as f64) / 20_000.0;
            let q = Vector3::new(a, -0.7 * a + 0.01, 0.93 * a - 0.02);
            let (f, r) = (Trig::new_low_latency(&q), Trig::new(&q));
            for k in 0..3 {
                if f.s[k].to_bits() != r.s[k].to_bits() || f.c[k].to_bits() != r.c[k].to_bits() {
                    worst += 1;
                }
            }
        }
        assert_eq!(worst, 0, "{worst} components differ");
    }
}
