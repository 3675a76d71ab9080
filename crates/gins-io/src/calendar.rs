//! Calendar dates and times of day from [`GpsTime`], for the writers of formats that print them (RTKLIB
//! `.pos` in GPST, NMEA and KML in UTC), and the GPS-UTC leap-second offset.
//!
//! All arithmetic is on integer nanoseconds: a time is rounded once, to the resolution the format prints,
//! and only then split into date and time of day, so a rounding carry (`23:59:59.9996` to the millisecond)
//! moves into the next second, minute, hour and day instead of printing `60.000`.

use ins_core::GpsTime;

/// GPS time minus UTC since 2017-01-01 00:00:00 UTC, s: 18 leap seconds, the value the GPS navigation
/// message has broadcast since then (no leap second has been announced after it).
///
/// GPS time has no leap seconds (it equalled UTC at 1980-01-06); UTC has had 18 inserted since. The offset
/// is not in a solution file (a receiver learns it from the navigation message), so the UTC writers take it
/// as a parameter with this default, right for recordings from 2017 on. Older recordings need the offset of
/// their date ([`gps_utc_offset_s`]: 14 s in 2008, say).
pub const GPS_UTC_OFFSET_S: i64 = 18;

/// Nanoseconds in a second.
const NS: i64 = 1_000_000_000;

/// Days from 1970-01-01 to 1980-01-06, the GPS epoch.
const GPS_EPOCH_DAYS: i64 = 3657;

/// The UTC dates (year, month) from which GPS - UTC stepped to 1, 2, ... 18 s (IERS Bulletin C; each leap
/// second was inserted at the end of the day before).
const LEAP_STEPS: [(i64, i64); 18] = [
    (1981, 7),
    (1982, 7),
    (1983, 7),
    (1985, 7),
    (1988, 1),
    (1990, 1),
    (1991, 1),
    (1992, 7),
    (1993, 7),
    (1994, 7),
    (1996, 1),
    (1997, 7),
    (1999, 1),
    (2006, 1),
    (2009, 1),
    (2012, 7),
    (2015, 7),
    (2017, 1),
];

/// GPS time minus UTC at `time`, s, from the table of leap seconds inserted up to 2017-01-01 (18 s from
/// then on; 0 before 1981-07-01). A leap second announced after this code was written is not in the table.
pub fn gps_utc_offset_s(time: GpsTime) -> i64 {
    let mut offset = 0;
    for (k, &(y, m)) in LEAP_STEPS.iter().enumerate() {
        // The step happens at 00:00:00 UTC of the first day of the month, the GPS instant that is that UTC
        // time plus the new offset (k + 1 s).
        let step_gps_s = (days_from_civil(y, m, 1) - GPS_EPOCH_DAYS) * 86_400 + k as i64 + 1;
        if time.as_nanos().div_euclid(NS) >= step_gps_s {
            offset = k as i64 + 1;
        }
    }
    offset
}

/// Days from 1970-01-01 to a proleptic Gregorian date (H. Hinnant's `days_from_civil`).
pub(crate) fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The proleptic Gregorian date of a day count from 1970-01-01 (H. Hinnant's `civil_from_days`).
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// A calendar date and time of day, with the fraction of the second in units of the rounding step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Civil {
    pub year: i64,
    pub month: u32,
    pub day: u32,
    pub hour: u32,
    pub minute: u32,
    pub second: u32,
    /// The fraction of the second, in units of `10^-digits` s.
    pub frac: i64,
}

/// The calendar date and time of `time - offset_s` (0 for GPST, the leap seconds for UTC), rounded to
/// `digits` decimals of the second (0 to 9).
pub(crate) fn civil(time: GpsTime, offset_s: i64, digits: u32) -> Civil {
    let unit = 10i64.pow(9 - digits.min(9));
    let ns = time.as_nanos().saturating_sub(offset_s.saturating_mul(NS));
    // Round half up on the integer count (div_euclid floors, so negative times round the same way).
    let ns = (ns.saturating_add(unit / 2)).div_euclid(unit) * unit;
    let secs = ns.div_euclid(NS);
    let frac = ns.rem_euclid(NS) / unit;
    let days = secs.div_euclid(86_400);
    let sod = secs.rem_euclid(86_400);
    let (year, month, day) = civil_from_days(days + GPS_EPOCH_DAYS);
    Civil {
        year,
        month,
        day,
        hour: (sod / 3600) as u32,
        minute: (sod % 3600 / 60) as u32,
        second: (sod % 60) as u32,
        frac,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gps_epoch_and_a_rounding_carry_across_a_year_end() {
        let c = civil(GpsTime::EPOCH, 0, 3);
        assert_eq!((c.year, c.month, c.day, c.hour, c.minute, c.second, c.frac), (1980, 1, 6, 0, 0, 0, 0));
        // 2016-12-31 23:59:59.9996 GPST rounds to 2017-01-01 00:00:00.000 at 3 decimals.
        let t = GpsTime::from_nanos(((days_from_civil(2017, 1, 1) - GPS_EPOCH_DAYS) * 86_400) * NS - 400_000);
        let c = civil(t, 0, 3);
        assert_eq!((c.year, c.month, c.day, c.hour, c.minute, c.second, c.frac), (2017, 1, 1, 0, 0, 0, 0));
        let c = civil(t, 0, 4);
        assert_eq!((c.year, c.month, c.day, c.hour, c.second, c.frac), (2016, 12, 31, 23, 59, 9996));
    }

    #[test]
    fn leap_second_table_matches_known_dates() {
        let at = |y, m, d| GpsTime::from_nanos((days_from_civil(y, m, d) - GPS_EPOCH_DAYS) * 86_400 * NS);
        assert_eq!(gps_utc_offset_s(at(1980, 1, 6)), 0);
        assert_eq!(gps_utc_offset_s(at(2008, 6, 25)), 14);
        assert_eq!(gps_utc_offset_s(at(2016, 7, 8)), 17);
        assert_eq!(gps_utc_offset_s(at(2017, 1, 2)), GPS_UTC_OFFSET_S);
        // 2017-01-01 00:00:00 UTC is 00:00:18 GPST: the offset is 17 s one second before, 18 s at it.
        let step = at(2017, 1, 1).add_nanos(18 * NS);
        assert_eq!(gps_utc_offset_s(step.add_nanos(-NS)), 17);
        assert_eq!(gps_utc_offset_s(step), 18);
    }
}
