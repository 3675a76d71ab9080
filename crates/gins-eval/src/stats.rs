//! Summary statistics of outage sweeps (`docs/sweep-protocol.md` in the repository) and solution comparisons.
//!
//! [`OutageResult`] and [`SweepSummary`] are `Serialize` / `Deserialize` (serde is a dependency of this crate
//! anyway, for the run configurations): a NaN ("no figure": a sweep without outages, a sigma the navigator
//! does not have) is written as `null` and read back as NaN, so a summary survives JSON unchanged.

use serde::{Deserialize, Serialize};

/// NaN as `null` and back, for `f64` and `[f64; 3]` fields (JSON has no NaN; serde_json would write `null`
/// and then refuse to read it).
mod nan_null {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    fn opt(v: f64) -> Option<f64> {
        v.is_finite().then_some(v)
    }

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        opt(*v).serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    pub mod three {
        use super::*;

        pub fn serialize<S: Serializer>(v: &[f64; 3], s: S) -> Result<S::Ok, S::Error> {
            [opt(v[0]), opt(v[1]), opt(v[2])].serialize(s)
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
            Ok(<[Option<f64>; 3]>::deserialize(d)?.map(|x| x.unwrap_or(f64::NAN)))
        }
    }
}

/// One outage of a sweep: end error, drift and the navigator's own sigma, all north/east/up in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutageResult {
    /// Outage start, seconds of GPS week.
    #[serde(with = "nan_null")]
    pub start_sow_s: f64,
    /// End error `p_nav(t_k + L) - p_ref(t_k + L)`, north/east/up, m.
    #[serde(with = "nan_null::three")]
    pub end_error_neu_m: [f64; 3],
    /// Drift `e_k - (p_nav(t_k) - p_ref(t_k))`, north/east/up, m.
    #[serde(with = "nan_null::three")]
    pub drift_neu_m: [f64; 3],
    /// The navigator's 1-sigma north/east/up position uncertainty at the outage end, m.
    #[serde(with = "nan_null::three")]
    pub sigma_neu_m: [f64; 3],
    /// The navigator's 1-sigma north/east/up uncertainty of the position change over the outage, m (from
    /// a position clone at the outage start): what the drift is to be compared with.
    #[serde(with = "nan_null::three")]
    pub drift_sigma_neu_m: [f64; 3],
}

/// The protocol's summary row for one data set and variant. Without outages (`count == 0`) there is no
/// figure: every length and share is NaN, never a zero that reads as a perfect result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSummary {
    /// Outages used.
    pub count: usize,
    /// Outages skipped (no reference at the end epoch, navigator not ready, ...).
    pub skipped: usize,
    /// RMS north, east, up, m.
    #[serde(with = "nan_null::three")]
    pub rms_neu_m: [f64; 3],
    /// RMS horizontal, `sqrt(mean(eN^2 + eE^2))`, m.
    #[serde(with = "nan_null")]
    pub rms_horizontal_m: f64,
    /// 95th percentile of the horizontal error, m.
    #[serde(with = "nan_null")]
    pub p95_horizontal_m: f64,
    /// Largest horizontal error, m.
    #[serde(with = "nan_null")]
    pub max_horizontal_m: f64,
    /// Share of outages with `|e| <= sigma`, per axis (0..1); for drift summaries against the drift's own
    /// sigma.
    #[serde(with = "nan_null::three")]
    pub within_sigma: [f64; 3],
}

/// Which error of an outage a summary is computed from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    /// End error against the reference.
    EndError,
    /// Growth over the outage alone (for metre-level GNSS).
    Drift,
}

impl SweepSummary {
    /// Summarise outages by end error or by drift. The sigma share compares the same quantity with the
    /// navigator's sigma at the outage end.
    pub fn from_outages(outages: &[OutageResult], skipped: usize, kind: ErrorKind) -> Self {
        let n = outages.len();
        if n == 0 {
            return Self {
                count: 0,
                skipped,
                rms_neu_m: [f64::NAN; 3],
                rms_horizontal_m: f64::NAN,
                p95_horizontal_m: f64::NAN,
                max_horizontal_m: f64::NAN,
                within_sigma: [f64::NAN; 3],
            };
        }
        let pick = |o: &OutageResult| match kind {
            ErrorKind::EndError => (o.end_error_neu_m, o.sigma_neu_m),
            ErrorKind::Drift => (o.drift_neu_m, o.drift_sigma_neu_m),
        };
        let mut sq = [0.0; 3];
        let mut within = [0usize; 3];
        let mut horiz: Vec<f64> = Vec::with_capacity(n);
        for o in outages {
            let (e, sig) = pick(o);
            for i in 0..3 {
                sq[i] += e[i] * e[i];
                if e[i].abs() <= sig[i] {
                    within[i] += 1;
                }
            }
            horiz.push((e[0] * e[0] + e[1] * e[1]).sqrt());
        }
        horiz.sort_by(f64::total_cmp);
        let nf = n as f64;
        Self {
            count: n,
            skipped,
            rms_neu_m: [(sq[0] / nf).sqrt(), (sq[1] / nf).sqrt(), (sq[2] / nf).sqrt()],
            rms_horizontal_m: ((sq[0] + sq[1]) / nf).sqrt(),
            p95_horizontal_m: percentile_sorted(&horiz, 0.95),
            max_horizontal_m: *horiz.last().unwrap_or(&0.0),
            within_sigma: [within[0] as f64 / nf, within[1] as f64 / nf, within[2] as f64 / nf],
        }
    }
}

/// Percentile of sorted data by linear interpolation between closest ranks; `q` in [0, 1].
pub fn percentile_sorted(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let pos = q.clamp(0.0, 1.0) * (n - 1) as f64;
            let lo = pos.floor() as usize;
            let hi = pos.ceil() as usize;
            sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
        }
    }
}

/// Mean and (population) standard deviation.
pub fn mean_std(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|a| (a - m) * (a - m)).sum::<f64>() / n;
    (m, v.sqrt())
}

/// Root mean square.
pub fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    (x.iter().map(|a| a * a).sum::<f64>() / x.len() as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn o(e: [f64; 3], s: [f64; 3]) -> OutageResult {
        OutageResult {
            start_sow_s: 0.0,
            end_error_neu_m: e,
            drift_neu_m: [0.0; 3],
            sigma_neu_m: s,
            drift_sigma_neu_m: s,
        }
    }

    #[test]
    fn summary_matches_hand_computation() {
        let v = [o([3.0, 4.0, 1.0], [1.0, 5.0, 2.0]), o([0.0, 0.0, -1.0], [1.0, 1.0, 0.5])];
        let s = SweepSummary::from_outages(&v, 3, ErrorKind::EndError);
        assert_eq!(s.count, 2);
        assert_eq!(s.skipped, 3);
        assert!((s.rms_neu_m[0] - (4.5f64).sqrt()).abs() < 1e-12);
        assert!((s.rms_horizontal_m - (25.0f64 / 2.0).sqrt()).abs() < 1e-12);
        assert!((s.max_horizontal_m - 5.0).abs() < 1e-12);
        assert_eq!(s.within_sigma, [0.5, 1.0, 0.5]);
        // p95 of [0, 5] by linear interpolation.
        assert!((s.p95_horizontal_m - 4.75).abs() < 1e-12);
    }

    #[test]
    fn empty_sweep_has_no_figures() {
        let s = SweepSummary::from_outages(&[], 7, ErrorKind::Drift);
        assert_eq!((s.count, s.skipped), (0, 7));
        // No outage, no figure: a 0.000 would read as a perfect navigator.
        assert!(s.rms_neu_m.iter().chain(&s.within_sigma).all(|x| x.is_nan()));
        assert!(s.rms_horizontal_m.is_nan() && s.p95_horizontal_m.is_nan() && s.max_horizontal_m.is_nan());
    }
}

#[cfg(test)]
mod serde_tests {
    use super::*;

    /// A summary without outages (all NaN) and one with figures both come back from JSON unchanged
    /// (NaN compared as NaN: `PartialEq` would call them different).
    #[test]
    fn summaries_round_trip_through_json_with_nulls() {
        let o = OutageResult {
            start_sow_s: 152_300.0,
            end_error_neu_m: [0.41, -0.22, 0.13],
            drift_neu_m: [0.1, 0.2, f64::NAN],
            sigma_neu_m: [0.35, 0.30, 0.2],
            drift_sigma_neu_m: [f64::NAN; 3],
        };
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x == y || (x.is_nan() && y.is_nan()));
        let text = serde_json::to_string(&o).unwrap();
        assert!(text.contains(r#""drift_sigma_neu_m":[null,null,null]"#), "{text}");
        let back: OutageResult = serde_json::from_str(&text).unwrap();
        assert!(same(&back.drift_neu_m, &o.drift_neu_m) && back.end_error_neu_m == o.end_error_neu_m);
        for s in [
            SweepSummary::from_outages(&[], 4, ErrorKind::EndError),
            SweepSummary::from_outages(&[o], 0, ErrorKind::EndError),
        ] {
            let text = serde_json::to_string(&s).unwrap();
            let b: SweepSummary = serde_json::from_str(&text).unwrap();
            assert_eq!((b.count, b.skipped), (s.count, s.skipped));
            assert!(same(&b.rms_neu_m, &s.rms_neu_m) && same(&b.within_sigma, &s.within_sigma), "{text}");
            assert!(same(
                &[b.rms_horizontal_m, b.p95_horizontal_m, b.max_horizontal_m],
                &[s.rms_horizontal_m, s.p95_horizontal_m, s.max_horizontal_m]
            ));
        }
        let empty = serde_json::to_value(SweepSummary::from_outages(&[], 4, ErrorKind::EndError)).unwrap();
        assert_eq!(empty["rms_horizontal_m"], serde_json::Value::Null);
    }
}
