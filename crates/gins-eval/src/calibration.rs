//! The convergence summary of the self-calibration estimates at the end of a run: per component its prior,
//! final value and sigma, the time it took to settle, and whether the data observed it at all.
//!
//! Definitions (SI inside, the solution file's units in the table):
//! - *time to settle*: from the first epoch the parameter is a filter state to the first epoch `t_s` such that
//!   at every epoch from `t_s` to the end the estimate is within `2 sigma_final` of the final estimate
//!   (`|x(t) - x_final| <= 2 sigma_final`). A parameter that keeps wandering settles late, or at the last
//!   epoch; that is what the number should say.
//! - *unobservable*: the final sigma is more than 90 % of the prior sigma ([`UNOBSERVABLE_RATIO`]): the
//!   measurements shrank it by less than 10 %, so the estimate is the prior's starting value plus noise.

use std::fmt::Write as _;

use gins_io::CalibrationParam;
use gins_nav::{CalibrationEstimates, NavConfig};
use ins_core::GpsTime;

/// A final sigma above this fraction of the prior marks a component unobservable.
pub const UNOBSERVABLE_RATIO: f64 = 0.9;

/// The summary of one component of one calibration parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentSummary {
    /// The parameter.
    pub param: CalibrationParam,
    /// The component's column name in the solution file (unit in the name).
    pub column: &'static str,
    /// The SI value of one unit of the column (to print in the file's unit).
    pub si_per_unit: f64,
    /// Prior sigma, SI.
    pub prior_sigma: f64,
    /// The first estimate, SI.
    pub first_value: f64,
    /// Final estimate, SI.
    pub final_value: f64,
    /// Final sigma, SI.
    pub final_sigma: f64,
    /// Time to settle (module docs), s from the epoch the parameter came in.
    pub settle_s: f64,
    /// When the parameter came in.
    pub since: GpsTime,
}

impl ComponentSummary {
    /// Whether the data left it unobservable (module docs; a NaN sigma counts as unobservable).
    pub fn unobservable(&self) -> bool {
        self.final_sigma.is_nan() || self.final_sigma > UNOBSERVABLE_RATIO * self.prior_sigma
    }
}

/// The prior sigmas (SI) of the parameters a navigator configuration estimates, per component.
fn prior_sigma(p: CalibrationParam, n: &NavConfig) -> Option<f64> {
    let c = &n.calibration;
    match p {
        CalibrationParam::TimeOffset => c.time_offset.map(|m| m.sigma),
        CalibrationParam::AntennaLeverArm => n.lever_arm_state.map(|m| m.sigma),
        CalibrationParam::Mounting => c.mounting.map(|m| m.sigma),
        CalibrationParam::WheelScale => n.odometer_scale.map(|m| m.sigma),
        CalibrationParam::WheelLatency => c.wheel_latency.map(|m| m.sigma),
        CalibrationParam::WheelLeverArm => c.wheel_lever_arm.map(|m| m.sigma),
        _ => None,
    }
}

/// Summarise the estimates of a run (`times[i]` is the epoch of `track[i]`) for the parameters `nav`
/// estimates. Parameters that never became states (the run never left alignment) are left out.
pub fn summarise(times: &[GpsTime], track: &[CalibrationEstimates], nav: &NavConfig) -> Vec<ComponentSummary> {
    let mut out = Vec::new();
    for p in CalibrationParam::ALL {
        let Some(prior) = prior_sigma(p, nav) else { continue };
        let series: Vec<(GpsTime, Vec<f64>, Vec<f64>)> =
            times.iter().zip(track).filter_map(|(t, e)| p.get(e).map(|(v, s)| (*t, v, s))).collect();
        let (Some(first), Some(last)) = (series.first(), series.last()) else { continue };
        for (k, column) in p.value_columns().iter().enumerate() {
            let (x_end, s_end) = (last.1[k], last.2[k]);
            // Walk back from the end while the estimate stays within 2 final sigmas of the final value.
            let mut settle_at = last.0;
            for (t, v, _) in series.iter().rev() {
                if (v[k] - x_end).abs() > 2.0 * s_end {
                    break;
                }
                settle_at = *t;
            }
            out.push(ComponentSummary {
                param: p,
                column,
                si_per_unit: p.si_per_unit(),
                prior_sigma: prior,
                first_value: first.1[k],
                final_value: x_end,
                final_sigma: s_end,
                settle_s: settle_at.seconds_since(first.0),
                since: first.0,
            });
        }
    }
    out
}

/// The summary as a Markdown table, one row per component, with a warning line per unobservable one.
pub fn table(rows: &[ComponentSummary]) -> String {
    let mut s = String::from(
        "| parameter | start | final | final sigma | prior sigma | sigma/prior | settled after |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let u = r.si_per_unit;
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} | {:.0} s{} |",
            r.column,
            r.first_value / u,
            r.final_value / u,
            r.final_sigma / u,
            r.prior_sigma / u,
            r.final_sigma / r.prior_sigma,
            r.settle_s,
            if r.unobservable() { " (unobservable)" } else { "" },
        );
    }
    for r in rows.iter().filter(|r| r.unobservable()) {
        let _ = writeln!(
            s,
            "warning: {} ({}): its sigma shrank by {:.0} % of the prior only: the data do not observe it; the \
             estimate is the starting value plus noise",
            r.column,
            r.param.label(),
            100.0 * (1.0 - r.final_sigma / r.prior_sigma),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use gins_nav::Estimate;
    use ins_kf::ErrorModel;

    fn t(s: f64) -> GpsTime {
        GpsTime::from_week_sow(2000, 1000.0 + s).expect("valid time")
    }

    #[test]
    fn settle_time_is_the_last_excursion_beyond_two_final_sigmas() {
        let mut nav = NavConfig::siimu01();
        nav.calibration.time_offset = Some(ErrorModel::random_constant(0.1));
        nav.calibration.wheel_latency = Some(ErrorModel::random_constant(0.3));
        // Time offset: 0 -> -0.25 s with sigma 0.1 -> 0.002 s; the last excursion beyond 2 sigma = 4 ms of the
        // final -0.25 s is at 30 s (-0.245), so it settles at 31 s. The latency's sigma never shrinks.
        let values = [0.0, -0.2, -0.245, -0.249, -0.2505, -0.2501];
        let times = [0.0, 10.0, 30.0, 31.0, 50.0, 100.0].map(t);
        let track: Vec<CalibrationEstimates> = values
            .iter()
            .enumerate()
            .map(|(i, v)| CalibrationEstimates {
                time_offset_s: Some(Estimate { value: *v, sigma: if i == 5 { 0.002 } else { 0.01 } }),
                wheel_latency_s: Some(Estimate { value: 0.0, sigma: 0.29 }),
                ..Default::default()
            })
            .collect();
        let s = summarise(&times, &track, &nav);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].column, "time_offset_s");
        assert!((s[0].settle_s - 31.0).abs() < 1e-9, "{}", s[0].settle_s);
        assert!(!s[0].unobservable());
        assert!(s[1].unobservable(), "0.29 of a 0.3 prior is only 3 % smaller");
        let text = table(&s);
        assert!(text.contains("warning: wheel_latency_s"), "{text}");
        assert!(!text.contains("warning: time_offset_s"), "{text}");
    }
}
