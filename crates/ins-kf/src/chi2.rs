//! Chi-square distribution: CDF through the regularised lower incomplete gamma function, and its quantile
//! by Newton iteration. Numerical Recipes 3rd ed. §6.1-6.2 (Lanczos log-gamma, series / continued fraction).

use crate::Error;

fn ln_gamma(x: f64) -> f64 {
    // Lanczos, g = 7, n = 9 (accurate to ~1e-15 for x > 0).
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = core::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * core::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised lower incomplete gamma `P(a, x)`.
fn gamma_p(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    let gln = ln_gamma(a);
    if x < a + 1.0 {
        let mut ap = a;
        let mut sum = 1.0 / a;
        let mut del = sum;
        for _ in 0..500 {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if del.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        sum * (-x + a * x.ln() - gln).exp()
    } else {
        // Continued fraction for Q(a, x) (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..500 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-16 {
                break;
            }
        }
        1.0 - (-x + a * x.ln() - gln).exp() * h
    }
}

/// Chi-square cumulative distribution function with `dof` degrees of freedom at `x`.
pub fn chi_square_cdf(x: f64, dof: usize) -> f64 {
    if dof == 0 {
        return 1.0;
    }
    gamma_p(0.5 * dof as f64, 0.5 * x)
}

/// The `p` quantile of the chi-square distribution with `dof >= 1` degrees of freedom: the `x` with
/// `P(chi2 <= x) = p`. Wilson-Hilferty start, then Newton on the CDF (relative accuracy ~1e-12).
pub fn chi_square_quantile(p: f64, dof: usize) -> Result<f64, Error> {
    if !(p > 0.0 && p < 1.0) {
        return Err(Error::BadProbability { value: p });
    }
    if dof == 0 {
        return Err(Error::Dimension { quantity: "chi-square degrees of freedom", expected: 1, found: 0 });
    }
    let k = dof as f64;
    // Normal quantile (Acklam-free: bisection-safe rational approximation, Abramowitz & Stegun 26.2.23).
    let z = {
        let q = if p < 0.5 { p } else { 1.0 - p };
        let t = (-2.0 * q.ln()).sqrt();
        let z0 = t
            - (2.515_517 + 0.802_853 * t + 0.010_328 * t * t)
                / (1.0 + 1.432_788 * t + 0.189_269 * t * t + 0.001_308 * t * t * t);
        if p < 0.5 { -z0 } else { z0 }
    };
    let h = 2.0 / (9.0 * k);
    let mut x = (k * (1.0 - h + z * h.sqrt()).powi(3)).max(1e-3);
    let a = 0.5 * k;
    let gln = ln_gamma(a);
    let (mut lo, mut hi) = (0.0_f64, f64::INFINITY);
    for _ in 0..100 {
        let f = chi_square_cdf(x, dof) - p;
        if f < 0.0 {
            lo = lo.max(x);
        } else {
            hi = hi.min(x);
        }
        // pdf of chi2_k at x.
        let pdf = ((a - 1.0) * (0.5 * x).ln() - 0.5 * x - gln).exp() * 0.5;
        let mut next = if pdf > 0.0 { x - f / pdf } else { f64::NAN };
        if !(next > lo && next < hi && next.is_finite()) {
            next = if hi.is_finite() { 0.5 * (lo + hi) } else { 2.0 * x.max(1.0) };
        }
        if (next - x).abs() <= 1e-13 * x.max(1e-300) {
            return Ok(next);
        }
        x = next;
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn quantiles_match_tables() {
        // Reference values: scipy.stats.chi2.ppf.
        assert_relative_eq!(chi_square_quantile(0.95, 1).unwrap(), 3.841_458_820_694_124, max_relative = 1e-10);
        assert_relative_eq!(chi_square_quantile(0.95, 3).unwrap(), 7.814_727_903_251_178, max_relative = 1e-10);
        assert_relative_eq!(chi_square_quantile(0.99, 2).unwrap(), 9.210_340_371_976_182, max_relative = 1e-10);
        // Two degrees of freedom: closed form -2 ln(1 - p).
        for p in [1e-4, 0.3, 0.9, 0.999_999] {
            assert_relative_eq!(chi_square_quantile(p, 2).unwrap(), -2.0 * (1.0 - p).ln(), max_relative = 1e-10);
        }
        assert_relative_eq!(chi_square_quantile(1e-6, 1).unwrap(), 1.570_796_326_794_9e-12, max_relative = 1e-6);
        assert!(chi_square_quantile(1.0, 3).is_err());
        assert!(chi_square_quantile(f64::NAN, 3).is_err());
        assert!(chi_square_quantile(0.5, 0).is_err());
    }

    #[test]
    fn cdf_inverts_quantile() {
        for dof in [1, 2, 3, 6, 15, 40, 1000] {
            for p in [0.001, 0.05, 0.5, 0.95, 0.999_9] {
                let x = chi_square_quantile(p, dof).unwrap();
                assert_relative_eq!(chi_square_cdf(x, dof), p, max_relative = 1e-9);
            }
        }
    }
}
