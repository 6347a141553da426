//! Bracketing root finders: Brent's method for smooth scalar functions
//! (crossover frequencies), bisection on a predicate (stability
//! boundaries).

/// Brent's method (Brent 1973, as `scipy.optimize.brentq`): a root of `f`
/// in `[a, b]` where `f(a)` and `f(b)` have opposite signs (or one is 0),
/// to `|Δx| ≤ 2 ε |x| + xtol/2`. `None` without a bracket or when `f` is
/// not finite. At most 200 iterations.
pub fn brent<F: FnMut(f64) -> f64>(mut f: F, a: f64, b: f64, xtol: f64) -> Option<f64> {
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (f(a), f(b));
    if !fa.is_finite() || !fb.is_finite() {
        return None;
    }
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb.signum() == fc.signum() {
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
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return Some(b);
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation or secant.
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * m * s;
                q = 1.0 - s;
            } else {
                let qa = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * m * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
        if !fb.is_finite() {
            return None;
        }
    }
    Some(b)
}

/// Bisection on a fallible predicate: given `pred(lo) != pred(hi)`, shrink
/// the bracket until `hi − lo ≤ rtol · max(|lo|, |hi|)` and return it as
/// `(lo, hi)` with `pred(lo)` and `pred(hi)` unchanged. Geometric midpoints
/// when both ends are positive and more than a factor 4 apart (gains span
/// decades), arithmetic otherwise. At most 200 steps; the first error of
/// `pred` is returned.
pub fn bisect<E, P: FnMut(f64) -> Result<bool, E>>(
    mut pred: P,
    lo: f64,
    hi: f64,
    rtol: f64,
) -> Result<(f64, f64), E> {
    let (mut lo, mut hi) = (lo, hi);
    let at_lo = pred(lo)?;
    for _ in 0..200 {
        if (hi - lo).abs() <= rtol * lo.abs().max(hi.abs()) {
            break;
        }
        let mid = if lo > 0.0 && hi > 0.0 && (hi / lo > 4.0 || lo / hi > 4.0) {
            (lo * hi).sqrt()
        } else {
            0.5 * (lo + hi)
        };
        if pred(mid)? == at_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_roots_to_full_precision() {
        let r = brent(|x| x * x - 2.0, 0.0, 2.0, 1e-15).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-15);
        let r = brent(|x: f64| x.cos() - x, 0.0, 1.0, 0.0).unwrap();
        assert!((r.cos() - r).abs() < 1e-15);
        assert_eq!(brent(|x| x * x + 1.0, -1.0, 1.0, 1e-12), None);
    }

    #[test]
    fn bisection_brackets_the_switch() {
        let (lo, hi) = bisect(|x| Ok::<_, ()>(x < 3.7), 1.0, 100.0, 1e-13).unwrap();
        assert!(lo < 3.7 && hi >= 3.7 && (hi - lo) < 1e-12);
    }
}
