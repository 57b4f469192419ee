//! Bracketed scalar root finding (Brent's method) for event location.

/// Brent's method (inverse quadratic interpolation, secant and bisection) for a root of `f` in
/// `[a, b]`, given `fa = f(a)` and `fb = f(b)` of opposite signs (or one of them zero).
///
/// Stops when the bracket is at most `xtol + 4ε·|x|` wide, so the returned point is within
/// that distance of a root; at most `max_iter` further evaluations of `f`. Returns the best
/// point (smallest |f|) and the number of evaluations. If the signs do not bracket a root, the
/// endpoint with the smaller |f| is returned without evaluating `f`.
pub fn brent<F: FnMut(f64) -> f64>(
    mut f: F,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    xtol: f64,
    max_iter: usize,
) -> (f64, usize) {
    if fa == 0.0 {
        return (a, 0);
    }
    if fb == 0.0 {
        return (b, 0);
    }
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    if (fa > 0.0) == (fb > 0.0) {
        return (if fa.abs() < fb.abs() { a } else { b }, 0);
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    let mut evals = 0;
    loop {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 || evals >= max_iter {
            return (b, evals);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                // Secant.
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                // Inverse quadratic interpolation.
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
        evals += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_roots_to_tolerance() {
        let (x, n) = brent(|x| x.cos(), 0.0, 3.0, 1.0, 3f64.cos(), 1e-14, 100);
        assert!((x - std::f64::consts::FRAC_PI_2).abs() < 1e-13, "{x}");
        assert!(n < 20, "{n} evaluations");
        // A flat, nearly-degenerate root.
        let g = |x: f64| (x - 0.3).powi(3);
        let (x, _) = brent(g, 0.0, 1.0, g(0.0), g(1.0), 1e-12, 200);
        assert!((x - 0.3).abs() < 1e-4, "{x}"); // |f| is tiny long before x is exact
                                                // Step function: pure bracketing still converges.
        let h = |x: f64| if x < 0.123456789 { -1.0 } else { 1.0 };
        let (x, _) = brent(h, 0.0, 1.0, -1.0, 1.0, 1e-12, 200);
        assert!((x - 0.123456789).abs() <= 2e-12, "{x}");
    }

    #[test]
    fn endpoints_and_no_bracket() {
        assert_eq!(
            brent(|_| unreachable!(), 0.0, 1.0, 0.0, 1.0, 1e-12, 10),
            (0.0, 0)
        );
        assert_eq!(
            brent(|_| unreachable!(), 0.0, 1.0, -1.0, 0.0, 1e-12, 10),
            (1.0, 0)
        );
        assert_eq!(
            brent(|_| unreachable!(), 0.0, 1.0, 2.0, 1.0, 1e-12, 10),
            (1.0, 0)
        );
    }
}
