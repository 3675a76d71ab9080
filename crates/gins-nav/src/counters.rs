//! What the navigator did with its input: one row of counters per measurement kind.

use std::collections::BTreeMap;
use std::fmt;

/// The kinds of measurement the navigator applies, in the order it applies those of one epoch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MeasurementKind {
    /// GNSS position fix.
    Position,
    /// Change between two consecutive rejected fixes (a constant fix fault cancels in it).
    FixDisplacement,
    /// GNSS velocity.
    Velocity,
    /// Time-differenced carrier-phase double differences.
    DoubleDifference,
    /// Wheel (odometer) speed.
    Wheel,
    /// A user-defined model ([`crate::Observation::Model`]), by its label.
    User(&'static str),
    /// Non-holonomic constraint.
    Nhc,
    /// Zero-velocity update.
    Zupt,
}

impl MeasurementKind {
    /// Short name for tables and files.
    pub fn as_str(&self) -> &'static str {
        match self {
            MeasurementKind::Position => "position",
            MeasurementKind::FixDisplacement => "fix displacement",
            MeasurementKind::Velocity => "velocity",
            MeasurementKind::DoubleDifference => "double differences",
            MeasurementKind::Wheel => "wheel speed",
            MeasurementKind::User(l) => l,
            MeasurementKind::Nhc => "NHC",
            MeasurementKind::Zupt => "ZUPT",
        }
    }
}

/// With the `serde` feature a kind is written as a string (so that [`NavCounters::kinds`] is a JSON object):
/// `position`, `fix_displacement`, `velocity`, `double_difference`, `wheel`, `nhc`, `zupt`, and a user
/// model as `user:LABEL`. A user kind cannot be read back (its label is a `&'static str` of the program that
/// made it, not data): reading one is an error that names it.
#[cfg(feature = "serde")]
impl MeasurementKind {
    const NAMES: [(&'static str, MeasurementKind); 7] = [
        ("position", MeasurementKind::Position),
        ("fix_displacement", MeasurementKind::FixDisplacement),
        ("velocity", MeasurementKind::Velocity),
        ("double_difference", MeasurementKind::DoubleDifference),
        ("wheel", MeasurementKind::Wheel),
        ("nhc", MeasurementKind::Nhc),
        ("zupt", MeasurementKind::Zupt),
    ];
}

#[cfg(feature = "serde")]
impl serde::Serialize for MeasurementKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            MeasurementKind::User(label) => s.collect_str(&format_args!("user:{label}")),
            k => {
                let name = Self::NAMES.iter().find(|(_, v)| v == k).map_or("unknown", |(n, _)| n);
                s.serialize_str(name)
            }
        }
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for MeasurementKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Name;
        impl serde::de::Visitor<'_> for Name {
            type Value = MeasurementKind;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a measurement kind such as \"position\" or \"double_difference\"")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<MeasurementKind, E> {
                if let Some((_, k)) = MeasurementKind::NAMES.iter().find(|(n, _)| *n == v) {
                    return Ok(*k);
                }
                if v.starts_with("user:") {
                    return Err(E::custom(format_args!(
                        "measurement kind `{v}`: a user model's kind cannot be read back (its label is not data)"
                    )));
                }
                let names: Vec<&str> = MeasurementKind::NAMES.iter().map(|(n, _)| *n).collect();
                Err(E::custom(format_args!("unknown measurement kind `{v}` (one of {})", names.join(", "))))
            }
        }
        d.deserialize_str(Name)
    }
}

/// The fate of the measurements of one kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct KindCounters {
    /// Measurements offered.
    pub offered: u64,
    /// Applied with full weight.
    pub applied: u64,
    /// Applied with less than full weight (robust weighting).
    pub downweighted: u64,
    /// Rejected (too far from the prediction).
    pub rejected: u64,
    /// Applied without the gate (re-anchoring after a persistent fault, or while initialising).
    pub ungated: u64,
    /// Refused: the model could not be formed (bad values, too few satellites), or the measurement was not
    /// at the INS epoch.
    pub refused: u64,
    /// Not used because of the navigator's state (not initialised, heading unknown).
    pub not_used: u64,
}

impl KindCounters {
    /// Applied in any way (full, reduced weight or ungated).
    pub fn used(&self) -> u64 {
        self.applied + self.downweighted + self.ungated
    }
}

/// Counters of what the navigator did with its input.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct NavCounters {
    /// IMU samples mechanized.
    pub imu_samples: u64,
    /// IMU gaps bridged by holding the rates.
    pub imu_gaps_bridged: u64,
    /// IMU gaps too long to bridge: the navigator re-initialised from the next fix.
    pub imu_gaps_reinitialised: u64,
    /// Heading re-seeded from the GNSS track while aligning.
    pub heading_reseeds: u64,
    /// Position re-anchored to the fixes after a persistent consistent offset.
    pub reanchors: u64,
    /// Covariance scaled up because the filter was overconfident (fading memory).
    pub fadings: u64,
    /// Fix faults detected: runs of rejected fixes that began with a jump against the INS prediction.
    pub faults_detected: u64,
    /// Fix faults over: the fixes came back to the INS prediction (a fault shorter than the fault window).
    pub faults_ended: u64,
    /// Updates of the fixes' sigma scale from an accepted fix's innovation (variance-component estimate).
    pub noise_adaptations: u64,
    /// Per measurement kind.
    pub kinds: BTreeMap<MeasurementKind, KindCounters>,
}

impl NavCounters {
    /// The counters of one kind (zeros if none was offered).
    pub fn kind(&self, k: MeasurementKind) -> KindCounters {
        self.kinds.get(&k).copied().unwrap_or_default()
    }

    pub(crate) fn bump(&mut self, k: MeasurementKind) -> &mut KindCounters {
        self.kinds.entry(k).or_default()
    }
}

impl fmt::Display for NavCounters {
    /// A table: one row per measurement kind, then the IMU and alignment events.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:<20} {:>8} {:>8} {:>12} {:>8} {:>8} {:>8} {:>8}",
            "measurement", "offered", "applied", "downweighted", "rejected", "ungated", "refused", "not used"
        )?;
        for (k, c) in &self.kinds {
            writeln!(
                f,
                "{:<20} {:>8} {:>8} {:>12} {:>8} {:>8} {:>8} {:>8}",
                k.as_str(),
                c.offered,
                c.applied,
                c.downweighted,
                c.rejected,
                c.ungated,
                c.refused,
                c.not_used
            )?;
        }
        write!(
            f,
            "IMU samples {}, gaps bridged {}, gaps re-initialised {}, heading re-seeds {}, re-anchors {}, fadings {}, \
             faults detected {}, faults over {}, noise adaptations {}",
            self.imu_samples,
            self.imu_gaps_bridged,
            self.imu_gaps_reinitialised,
            self.heading_reseeds,
            self.reanchors,
            self.fadings,
            self.faults_detected,
            self.faults_ended,
            self.noise_adaptations
        )
    }
}
