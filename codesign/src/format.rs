//! Numbers as text: the one home of every number format the tool prints (the run summary, the
//! `codesign fit` tables, `report.md`, the figures' labels, CSV cells, the batch table).
//!
//! - [`sig`]: significant digits (`report.md`, figure labels);
//! - [`fixed`]: a fixed number of decimals (the terminal summaries);
//! - [`plain`] and [`round_trip`]: the shortest text that reads back to the same number
//!   (CSV cells), without and with an exponent for very large or small magnitudes;
//! - [`compact`]: plain for ordinary magnitudes, scientific otherwise (the component library);
//! - [`three_digits`]: three significant digits as decimals (noise levels);
//! - [`margin`]: a stability margin (`inf`, the value, or `N/A`);
//! - [`eigen_pair`], [`eigen_pair_sig`], [`complex_sig`]: eigenvalues.
//!
//! `N/A` marks a value that does not exist (a failed trial's J, an undefined margin).
//!
//! ```
//! use codesign::format;
//! assert_eq!(format::sig(1234.5678, 4), "1235");
//! assert_eq!(format::sig(0.000123456, 4), "1.235e-4");
//! assert_eq!(format::fixed_or_na(Some(0.5), 4), "0.5000");
//! assert_eq!(format::fixed_or_na(None, 4), "N/A");
//! assert_eq!(format::round_trip(0.1), "0.1");
//! assert_eq!(format::compact(2.0e9), "2e9");
//! ```

use num_complex::Complex64;

/// The text of a value that does not exist.
pub const NA: &str = "N/A";

/// `x` with `digits` significant digits: fixed notation for magnitudes in `[1e-3, 1e5)`,
/// scientific otherwise; `N/A` for `NaN`, `inf`/`-inf` for infinities, never `-0`.
pub fn sig(x: f64, digits: usize) -> String {
    if x.is_nan() {
        return NA.into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if x == 0.0 {
        return "0".into();
    }
    let digits = digits.max(1);
    let a = x.abs();
    let s = if (1e-3..1e5).contains(&a) {
        let exp = a.log10().floor() as i32;
        let decimals = (digits as i32 - 1 - exp).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.prec$e}", prec = digits - 1)
    };
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".into()
    } else {
        s
    }
}

/// [`sig`], `N/A` for `None`.
pub fn sig_or_na(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| NA.into(), |v| sig(v, digits))
}

/// `x` with `decimals` decimals (`format!("{x:.4}")` for 4).
pub fn fixed(x: f64, decimals: usize) -> String {
    format!("{x:.decimals$}")
}

/// [`fixed`], `N/A` for `None`.
pub fn fixed_or_na(x: Option<f64>, decimals: usize) -> String {
    x.map_or_else(|| NA.into(), |v| fixed(v, decimals))
}

/// A stability margin: `inf` for an infinite one (the loop never reaches the limit), `value`'s
/// text otherwise, `N/A` where it is not defined.
pub fn margin(m: Option<f64>, value: impl Fn(f64) -> String) -> String {
    match m {
        Some(v) if v.is_infinite() => "inf".into(),
        Some(v) => value(v),
        None => NA.into(),
    }
}

/// The shortest text that reads back to `x`, never with an exponent (`0.1`, `3`, `1e-7` as
/// `0.0000001`).
pub fn plain(x: f64) -> String {
    format!("{x}")
}

/// The shortest text that reads back to `x`, with an exponent for very large or small
/// magnitudes (`0.1`, `3.0`, `1e-7`).
pub fn round_trip(x: f64) -> String {
    format!("{x:?}")
}

/// Plain ([`plain`]) for magnitudes in `[1e-3, 1e6)` and zero, scientific (`2e9`) otherwise.
pub fn compact(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        plain(x)
    }
}

/// Three significant digits written as decimals (`0.0123`, `12.3`, `1234`); zero and
/// non-finite values as [`plain`].
pub fn three_digits(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return plain(v);
    }
    let digits = (2 - v.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{v:.digits$}")
}

/// A pair of eigenvalues with `decimals` decimals: `re ± im i` for a complex pair (taken from
/// the first), `l1, l2` (real parts) otherwise.
pub fn eigen_pair(e: &[Complex64; 2], decimals: usize) -> String {
    if e[0].im != 0.0 {
        format!("{:.decimals$} ± {:.decimals$}i", e[0].re, e[0].im.abs())
    } else {
        format!("{:.decimals$}, {:.decimals$}", e[0].re, e[1].re)
    }
}

/// `re + im i` with `digits` significant digits (`re` alone when `im` is zero).
pub fn complex_sig(re: f64, im: f64, digits: usize) -> String {
    if im == 0.0 {
        sig(re, digits)
    } else if im > 0.0 {
        format!("{} + {}i", sig(re, digits), sig(im, digits))
    } else {
        format!("{} - {}i", sig(re, digits), sig(-im, digits))
    }
}

/// A pair of eigenvalues with `digits` significant digits: `re ± im i` for a conjugate pair,
/// each in [`complex_sig`] otherwise.
pub fn eigen_pair_sig(e: &[Complex64; 2], digits: usize) -> String {
    if e[0].im != 0.0 && (e[0].conj() - e[1]).norm() <= 1e-12 * e[0].norm().max(1.0) {
        format!("{} ± {}i", sig(e[0].re, digits), sig(e[0].im.abs(), digits))
    } else {
        format!(
            "{}, {}",
            complex_sig(e[0].re, e[0].im, digits),
            complex_sig(e[1].re, e[1].im, digits)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(sig(1234.5678, 4), "1235");
        assert_eq!(sig(0.012345, 4), "0.01235");
        assert_eq!(sig(-0.00001, 4), "-1.000e-5");
        assert_eq!(sig(123456.0, 4), "1.235e5");
        assert_eq!(sig(-0.00004, 1), "-4e-5");
        assert_eq!(sig(-1e-300 * 1e-300, 4), "0");
        assert_eq!(sig(f64::NAN, 4), "N/A");
        assert_eq!(sig(f64::INFINITY, 4), "inf");
        assert_eq!(sig(f64::NEG_INFINITY, 4), "-inf");
        assert_eq!(sig_or_na(None, 4), "N/A");
    }

    #[test]
    fn fixed_plain_and_compact() {
        assert_eq!(fixed(2.0 / 3.0, 4), "0.6667");
        assert_eq!(fixed_or_na(None, 2), "N/A");
        assert_eq!(plain(3.0), "3");
        assert_eq!(plain(1e-7), "0.0000001");
        assert_eq!(round_trip(3.0), "3.0");
        assert_eq!(round_trip(1e-7), "1e-7");
        assert_eq!(compact(100.0), "100");
        assert_eq!(compact(1e9), "1e9");
        assert_eq!(compact(0.0), "0");
        assert_eq!(three_digits(0.0123456), "0.0123");
        assert_eq!(three_digits(1234.5), "1234");
        assert_eq!(three_digits(f64::NAN), "NaN");
    }

    #[test]
    fn margins_and_eigenvalues() {
        let two = |v: f64| fixed(v, 2);
        assert_eq!(margin(Some(f64::INFINITY), two), "inf");
        assert_eq!(margin(Some(6.0206), two), "6.02");
        assert_eq!(margin(None, two), "N/A");
        let pair = [Complex64::new(-0.5, 2.0), Complex64::new(-0.5, -2.0)];
        assert_eq!(eigen_pair(&pair, 4), "-0.5000 ± 2.0000i");
        assert_eq!(eigen_pair_sig(&pair, 4), "-0.5000 ± 2.000i");
        let real = [Complex64::new(-1.0, 0.0), Complex64::new(-3.0, 0.0)];
        assert_eq!(eigen_pair(&real, 4), "-1.0000, -3.0000");
        assert_eq!(eigen_pair_sig(&real, 4), "-1.000, -3.000");
        assert_eq!(complex_sig(1.0, -2.0, 2), "1.0 - 2.0i");
    }
}
