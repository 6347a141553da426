//! Student-t quantiles for the confidence intervals of the fit.
//!
//! `F_ν(t) = 1 − ½ I_{ν/(ν+t²)}(ν/2, ½)` for `t ≥ 0`, with the regularised
//! incomplete beta function `I_x(a, b)` from its continued fraction
//! (modified Lentz, as in Numerical Recipes' `betacf`), inverted by
//! bisection. Real (non-integer) degrees of freedom are allowed: the fit's
//! effective degrees of freedom are not integers.

/// Regularised incomplete beta function `I_x(a, b)`, `0 ≤ x ≤ 1`, `a, b > 0`.
fn inc_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = libm::lgamma(a + b) - libm::lgamma(a) - libm::lgamma(b)
        + a * libm::log(x)
        + b * libm::log1p(-x);
    let front = libm::exp(ln_front);
    // The continued fraction converges fast for x < (a+1)/(a+b+2).
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_cf(x, a, b) / a
    } else {
        1.0 - front * beta_cf(1.0 - x, b, a) / b
    }
}

/// What the modified Lentz method puts in place of a zero denominator.
const TINY: f64 = 1e-300;

fn beta_cf(x: f64, a: f64, b: f64) -> f64 {
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=300 {
        let m = f64::from(m);
        let m2 = 2.0 * m;
        // The even and the odd step of the fraction.
        h *= lentz_step(m * (b - m) * x / ((qam + m2) * (a + m2)), &mut c, &mut d);
        let del = lentz_step(
            -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2)),
            &mut c,
            &mut d,
        );
        h *= del;
        if (del - 1.0).abs() < 1e-16 {
            break;
        }
    }
    h
}

/// One step of the modified Lentz method with the partial numerator `aa`:
/// update `c` and `d` (each kept off zero by `TINY`) and return the factor
/// `c d` of the convergent.
fn lentz_step(aa: f64, c: &mut f64, d: &mut f64) -> f64 {
    *d = 1.0 + aa * *d;
    if d.abs() < TINY {
        *d = TINY;
    }
    *c = 1.0 + aa / *c;
    if c.abs() < TINY {
        *c = TINY;
    }
    *d = 1.0 / *d;
    *d * *c
}

/// The Student-t CDF `F_ν(t)`.
#[must_use]
pub fn t_cdf(t: f64, nu: f64) -> f64 {
    let tail = 0.5 * inc_beta(nu / (nu + t * t), nu / 2.0, 0.5);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The Student-t quantile `t_{p, ν}` for `0.5 ≤ p < 1` and `ν > 0` (e.g.
/// `t_quantile(0.975, ν)` for a two-sided 95 % interval); `NaN` outside.
#[must_use]
pub fn t_quantile(p: f64, nu: f64) -> f64 {
    if !((0.5..1.0).contains(&p) && nu > 0.0 && nu.is_finite()) {
        return f64::NAN;
    }
    if p == 0.5 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, 1.0);
    while t_cdf(hi, nu) < p {
        hi *= 2.0;
        if hi > 1e300 {
            return f64::INFINITY;
        }
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_quantiles() {
        // Tables: t_{0.975,1} = 12.7062, t_{0.975,10} = 2.22814, z = 1.95996.
        assert!((t_quantile(0.975, 1.0) - 12.706_204_736).abs() < 1e-6);
        assert!((t_quantile(0.975, 10.0) - 2.228_138_852).abs() < 1e-8);
        assert!((t_quantile(0.975, 1e7) - 1.959_964).abs() < 1e-5);
        assert_eq!(t_quantile(0.5, 4.0), 0.0);
        assert!(t_quantile(0.975, 0.0).is_nan());
    }
}
