//! Conversions between [`GpsTime`] and [`hifitime::Epoch`] (the `hifitime` feature).
//!
//! Both count GPS time (GPST) exactly: a [`GpsTime`] is integer nanoseconds since the GPS epoch,
//! 1980-01-06 00:00:00 UTC, and a hifitime `Epoch` in `TimeScale::GPST` is a `Duration` (centuries and
//! nanoseconds) since that same instant. The conversion is therefore the identity on the nanosecond count,
//! exact both ways: no floating point is involved. GPST has no leap seconds; an `Epoch` in any other time
//! scale is first converted to GPST by hifitime (UTC with its leap-second table, TAI as GPST + 19 s exactly;
//! TDB and ET through hifitime's own models, which are not integer-nanosecond exact).

use hifitime::{Duration, Epoch, TimeScale};

use crate::{Error, GpsTime};

impl GpsTime {
    /// This time as a hifitime `Epoch` in the GPST time scale (exact).
    pub fn to_epoch(self) -> Epoch {
        Epoch::from_duration(Duration::from_total_nanoseconds(i128::from(self.as_nanos())), TimeScale::GPST)
    }

    /// The GPS time of a hifitime `Epoch` in any time scale (converted to GPST by hifitime first; exact for
    /// GPST, TAI, TT, GST, BDT, QZSST and UTC). Error [`Error::OutOfRange`] beyond the range of
    /// [`GpsTime`] (about 292 years either side of 1980).
    pub fn from_epoch(epoch: &Epoch) -> Result<Self, Error> {
        let ns = epoch.to_gpst_duration().total_nanoseconds();
        i64::try_from(ns).map(GpsTime::from_nanos).map_err(|_| Error::OutOfRange {
            quantity: "hifitime epoch: GPST nanoseconds since 1980",
            value: ns as f64,
        })
    }
}

impl From<GpsTime> for Epoch {
    fn from(t: GpsTime) -> Epoch {
        t.to_epoch()
    }
}

impl TryFrom<Epoch> for GpsTime {
    type Error = Error;
    fn try_from(e: Epoch) -> Result<GpsTime, Error> {
        GpsTime::from_epoch(&e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::NS_PER_WEEK;

    /// The GPS epoch is the same instant in both crates, stated through hifitime's UTC calendar.
    #[test]
    fn gps_epochs_agree() {
        let e = Epoch::from_gregorian_utc_hms(1980, 1, 6, 0, 0, 0);
        assert_eq!(GpsTime::from_epoch(&e).unwrap(), GpsTime::EPOCH);
        assert_eq!(GpsTime::EPOCH.to_epoch().to_gpst_duration().total_nanoseconds(), 0);
    }

    /// Week rollovers of the 10-bit broadcast week number (1999-08-22 is week 1024, 2019-04-07 week 2048):
    /// the nanosecond on each side maps to hifitime's GPST calendar date exactly, both ways.
    #[test]
    fn week_rollovers_are_exact_both_ways() {
        for (week, (y, m, d)) in [(1024u32, (1999, 8, 22)), (2048, (2019, 4, 7))] {
            let t = GpsTime::from_week_sow(week, 0.0).unwrap();
            let e = Epoch::from_gregorian(y, m, d, 0, 0, 0, 0, TimeScale::GPST);
            assert_eq!(t.to_epoch(), e);
            assert_eq!(GpsTime::from_epoch(&e).unwrap(), t);
            let before = t.add_nanos(-1);
            let e_before = Epoch::from_gregorian(y, m, d - 1, 23, 59, 59, 999_999_999, TimeScale::GPST);
            assert_eq!(before.to_epoch(), e_before);
            assert_eq!(GpsTime::from_epoch(&e_before).unwrap(), before);
            assert_eq!(before.week(), i64::from(week) - 1);
        }
    }

    /// The leap second at the end of 2016 (GPS - UTC went from 17 to 18 s): UTC 2016-12-31 23:59:59 is
    /// GPST 2017-01-01 00:00:16 and UTC 2017-01-01 00:00:00 is GPST 00:00:18, week 1930 (which starts on
    /// that Sunday). GPS time runs on through the leap second: the two UTC labels one second apart are two
    /// GPS seconds apart.
    #[test]
    fn leap_second_2016_through_hifitime_utc() {
        let before = GpsTime::from_epoch(&Epoch::from_gregorian_utc_hms(2016, 12, 31, 23, 59, 59)).unwrap();
        let after = GpsTime::from_epoch(&Epoch::from_gregorian_utc_hms(2017, 1, 1, 0, 0, 0)).unwrap();
        assert_eq!(before, GpsTime::from_week_sow(1930, 16.0).unwrap());
        assert_eq!(after, GpsTime::from_week_sow(1930, 18.0).unwrap());
        assert_eq!(after.as_nanos() - before.as_nanos(), 2_000_000_000);
        // And back: the GPST epoch of 18 s of week 1930 is 00:00:00 UTC.
        let utc = after.to_epoch().to_time_scale(TimeScale::UTC);
        assert_eq!(utc, Epoch::from_gregorian_utc_hms(2017, 1, 1, 0, 0, 0));
    }

    /// TAI runs 19 s ahead of GPST, exactly, at any date: the TAI clock reads 00:00:37 when GPST reads
    /// 00:00:18 on 2017-01-01, and a TAI epoch converts back to the same nanosecond.
    #[test]
    fn tai_is_gpst_plus_19_s() {
        let t = GpsTime::from_week_sow(1930, 18.000_000_001).unwrap();
        let tai = Epoch::from_gregorian(2017, 1, 1, 0, 0, 37, 1, TimeScale::TAI);
        assert_eq!(GpsTime::from_epoch(&tai).unwrap(), t);
        assert_eq!(t.to_epoch().to_time_scale(TimeScale::TAI), tai);
    }

    /// Beyond the i64 range of GpsTime: an error, not a wrapped time.
    #[test]
    fn out_of_range_epoch_is_an_error() {
        let far = Epoch::from_gregorian(2500, 1, 1, 0, 0, 0, 0, TimeScale::GPST);
        assert!(matches!(GpsTime::from_epoch(&far), Err(Error::OutOfRange { .. })));
    }

    proptest::proptest! {
        /// Any GpsTime goes to an Epoch and back unchanged, to the nanosecond, and its week and nanoseconds
        /// of week agree with hifitime's count of GPST nanoseconds.
        #[test]
        fn round_trip_is_exact(ns in -i64::MAX..i64::MAX) {
            let t = GpsTime::from_nanos(ns);
            let e = t.to_epoch();
            proptest::prop_assert_eq!(GpsTime::try_from(e).unwrap(), t);
            let total = e.to_gpst_duration().total_nanoseconds();
            proptest::prop_assert_eq!(total, i128::from(t.week()) * i128::from(NS_PER_WEEK) + i128::from(ns.rem_euclid(NS_PER_WEEK)));
        }
    }
}
