//! The trigonometry of a configuration, computed once and shared by every generated function.

use nalgebra::Vector3;
use wide::f64x4;

/// `s[k] = sin(q[k])`, `c[k] = cos(q[k])`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    pub s: [f64; 3],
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
                worst = worst.max((a.s[k] - b.s[k]).abs()).max((a.c[k] - b.c[k]).abs());
            }
        }
        assert!(worst < 4.0 * f64::EPSILON, "max deviation {worst:e}");
    }
}
