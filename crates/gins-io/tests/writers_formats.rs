//! The writers for other tools' formats: RTKLIB `.pos` (read back by the project's RTKLIB reader), KML
//! (parsed back as XML), GeoJSON (parsed back as JSON), NMEA GGA/RMC (checksums against published
//! sentences, fields decoded back), and the decimation that feeds them.

mod common;

use std::collections::BTreeSet;

use common::{data_dir, scratch};
use gins_io::geojson::{self, Map, PointFeature, Value};
use gins_io::kml::{self, KmlAltitude, KmlOptions};
use gins_io::nmea::{self, NmeaOptions};
use gins_io::rtklib_pos::{self, PosOptions, PosQuality};
use gins_io::{FilterStatus, HeightDatum, SolutionRow, decimate, decimate_by, gps_utc_offset_s, rtklib};
use ins_core::{Euler, Geodetic, GpsTime};
use nalgebra::Vector3;
use proptest::prelude::*;

const NS: i64 = 1_000_000_000;

fn row_at(time: GpsTime, lat_deg: f64, lon_deg: f64, h_m: f64, status: FilterStatus) -> SolutionRow {
    SolutionRow {
        time,
        position: Geodetic::from_degrees(lat_deg, lon_deg, h_m),
        vel_ned_mps: Vector3::new(3.0, -4.0, 0.25),
        euler: Euler::from_degrees(0.5, -1.0, 306.87),
        sigma_pos_ned_m: Vector3::new(0.02, 0.03, 0.05),
        sigma_vel_ned_mps: Vector3::new(0.01, 0.01, 0.02),
        sigma_euler_rad: Vector3::repeat(0.1f64.to_radians()),
        status,
        gyro_bias_radps: Vector3::repeat(1e-5),
        accel_bias_mps2: Vector3::repeat(1e-3),
    }
}

fn drive(n: usize) -> Vec<SolutionRow> {
    let t0 = GpsTime::from_week_sow(1485, 152_200.0).unwrap();
    (0..n)
        .map(|k| {
            let status = [FilterStatus::Aligning, FilterStatus::NineState, FilterStatus::Full][(k * 3 / n).min(2)];
            row_at(t0.add_nanos(k as i64 * NS / 10), 44.2325 + k as f64 * 1e-6, -76.4665, 39.9, status)
        })
        .collect()
}

// ------------------------------------------------------------------------------------------------ RTKLIB

fn status_strategy() -> impl Strategy<Value = FilterStatus> {
    prop_oneof![Just(FilterStatus::Aligning), Just(FilterStatus::NineState), Just(FilterStatus::Full)]
}

prop_compose! {
    fn rows_strategy()(
        week in 0u32..3000,
        sow_ns in 0i64..(604_800 * NS),
        steps in prop::collection::vec(
            (1_000_000i64..2 * NS, -89.9..89.9f64, -180.0..180.0f64, -500.0..9000.0f64,
             prop::array::uniform3(-60.0..60.0f64), prop::array::uniform3(0.0..50.0f64),
             prop::array::uniform3(0.0..2.0f64), status_strategy()),
            1..40),
    ) -> Vec<SolutionRow> {
        let mut t = GpsTime::from_nanos(week as i64 * 604_800 * NS + sow_ns);
        steps.into_iter().map(|(dt, lat, lon, h, v, sp, sv, status)| {
            t = t.add_nanos(dt);
            let mut r = row_at(t, lat, lon, h, status);
            r.vel_ned_mps = Vector3::from(v);
            r.sigma_pos_ned_m = Vector3::from(sp);
            r.sigma_vel_ned_mps = Vector3::from(sv);
            r
        }).collect()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any navigating rows read back through the project's RTKLIB reader to the printed precision:
    /// 0.5e-9 deg in latitude and longitude (half the last digit of `%14.9f`), 0.05 mm in height and in the
    /// position sigmas (`%10.4f`, `%8.4f`), 0.005 mm/s in velocity (`%10.5f`), 0.5 ms in time (`ss.sss`);
    /// plus 1e-12 deg for the degree-radian conversions of f64.
    #[test]
    fn pos_round_trips_through_the_rtklib_reader(rows in rows_strategy()) {
        let dir = scratch("pos-prop");
        let path = dir.join("run.pos");
        let opts = PosOptions::default();
        let written: Vec<&SolutionRow> = rows.iter().filter(|r| r.status != FilterStatus::Aligning).collect();
        rtklib_pos::write_pos(&path, &rows, &opts).unwrap();
        if written.is_empty() {
            // A header and no line: the reader says "no data rows".
            prop_assert!(rtklib::read_pos(&path, HeightDatum::Ellipsoid).is_err());
            return Ok(());
        }
        let back = rtklib::read_pos(&path, HeightDatum::Ellipsoid).unwrap();
        prop_assert_eq!(back.len(), written.len());
        for (r, f) in written.iter().zip(&back) {
            prop_assert!((f.time.as_nanos() - r.time.as_nanos()).abs() <= 500_000, "{} vs {}", f.time, r.time);
            let dlat = f.position.lat_rad.to_degrees() - r.position.lat_rad.to_degrees();
            let dlon = f.position.lon_rad.to_degrees() - r.position.lon_rad.to_degrees();
            prop_assert!(dlat.abs() <= 0.5e-9 + 1e-12 && dlon.abs() <= 0.5e-9 + 1e-12, "{dlat} {dlon}");
            prop_assert!((f.position.height_m - r.position.height_m).abs() <= 0.5e-4 + 1e-9);
            let q = if r.status == FilterStatus::Full { 2 } else { 5 };
            prop_assert_eq!(f.quality, Some(q));
            for k in 0..3 {
                // A sigma under the 0.1 mm resolution is written as 0.1 mm (never 0, which means "none").
                let sp = r.sigma_pos_ned_m[k].max(1e-4);
                prop_assert!((f.sigma_ned_m[k] - sp).abs() <= 0.5e-4 + 1e-9, "{} vs {sp}", f.sigma_ned_m[k]);
                let sv = r.sigma_vel_ned_mps[k].max(1e-5);
                prop_assert!((f.sigma_vel_ned_mps.unwrap()[k] - sv).abs() <= 0.5e-5 + 1e-12);
                prop_assert!((f.vel_ned_mps.unwrap()[k] - r.vel_ned_mps[k]).abs() <= 0.5e-5 + 1e-12);
            }
        }
    }
}

#[test]
fn pos_layout_is_rnx2rtkp_s() {
    let rows = drive(30);
    let text = rtklib_pos::to_pos_string(&rows, &PosOptions::default()).unwrap();
    let header: Vec<&str> = text.lines().take_while(|l| l.starts_with('%')).collect();
    let columns = header.last().unwrap();
    assert!(columns.starts_with("%  GPST") && columns.contains("latitude(deg)") && columns.contains("ratio"));
    assert!(columns.contains("vn(m/s)") && columns.contains("sdvun"), "{columns}");
    assert!(header.iter().any(|l| l.contains("full=2, 9-state=5, aligning=no line")), "{header:?}");
    let data: Vec<&str> = text.lines().filter(|l| !l.starts_with('%')).collect();
    // The first third is aligning: no line for it.
    assert_eq!(data.len(), 20);
    // rnx2rtkp's fixed widths: the time is 23 characters, then `%14.9f` with its separator.
    let first = data[0];
    assert_eq!(&first[..23], "2008/06/23 18:16:41.000");
    assert_eq!(&first[23..38], "   44.232510000");
    assert_eq!(first.split_whitespace().count(), 24);
    // Without velocity: the 15-column layout, read back without a velocity.
    let opts = PosOptions { velocity: false, quality: PosQuality::standalone_aided() };
    let dir = scratch("pos-15");
    let path = dir.join("run.pos");
    rtklib_pos::write_pos(&path, &rows, &opts).unwrap();
    let back = rtklib::read_pos(&path, HeightDatum::Ellipsoid).unwrap();
    assert_eq!(back.len(), 20);
    assert!(back.iter().all(|f| f.vel_ned_mps.is_none() && f.quality == Some(5)));
}

#[test]
fn pos_refuses_what_it_cannot_write_and_keeps_the_previous_file() {
    let dir = scratch("pos-bad");
    let path = dir.join("run.pos");
    let mut rows = drive(9);
    rtklib_pos::write_pos(&path, &rows, &PosOptions::default()).unwrap();
    let before = std::fs::read_to_string(&path).unwrap();
    rows[7].sigma_pos_ned_m.y = f64::NAN;
    let e = rtklib_pos::write_pos(&path, &rows, &PosOptions::default()).unwrap_err().to_string();
    assert!(e.contains("run.pos") && e.contains("row 7") && e.contains("sde"), "{e}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
    let bad = PosOptions { quality: PosQuality { full: Some(0), ..PosQuality::default() }, velocity: true };
    let e = rtklib_pos::write_pos(&path, &drive(9), &bad).unwrap_err().to_string();
    assert!(e.contains("quality 0") && e.contains("full"), "{e}");
    rows[7] = drive(9)[7];
    // 0.4 ms after row 7: the same printed millisecond.
    rows[8].time = rows[7].time.add_nanos(400_000);
    let e = rtklib_pos::write_pos(&path, &rows, &PosOptions::default()).unwrap_err().to_string();
    assert!(e.contains("row 8") && e.contains("row 7") && e.contains("millisecond"), "{e}");
    rows[8] = drive(9)[8];
    rows[8].position.lat_rad = f64::INFINITY;
    let e = rtklib_pos::write_pos(&path, &rows, &PosOptions::default()).unwrap_err().to_string();
    assert!(e.contains("row 8") && e.contains("latitude"), "{e}");
}

// ------------------------------------------------------------------------------------------------ KML

/// The events of a KML text that matter here, from a real XML parser: it fails on malformed XML, on
/// mismatched end tags and, here, on any entity reference other than the five XML predefines.
struct Kml {
    root: String,
    namespace: String,
    name: String,
    line_coordinates: Vec<String>,
    point_styles: Vec<String>,
    point_coordinates: Vec<String>,
    when: Vec<String>,
    placemarks: usize,
}

fn parse_kml(text: &str) -> Kml {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    reader.config_mut().check_end_names = true;
    let mut path: Vec<String> = Vec::new();
    let mut kml = Kml {
        root: String::new(),
        namespace: String::new(),
        name: String::new(),
        line_coordinates: Vec::new(),
        point_styles: Vec::new(),
        point_coordinates: Vec::new(),
        when: Vec::new(),
        placemarks: 0,
    };
    let mut text_buf = String::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) => {
                let n = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                if path.is_empty() {
                    kml.root = n.clone();
                    for a in e.attributes() {
                        let a = a.unwrap();
                        if a.key.as_ref() == b"xmlns" {
                            kml.namespace = String::from_utf8(a.value.to_vec()).unwrap();
                        }
                    }
                }
                if n == "Placemark" {
                    kml.placemarks += 1;
                }
                path.push(n);
                text_buf.clear();
            }
            Event::Text(t) => text_buf.push_str(&t.decode().unwrap()),
            Event::GeneralRef(r) => {
                if let Some(c) = r.resolve_char_ref().unwrap() {
                    text_buf.push(c);
                    continue;
                }
                let c = match r.decode().unwrap().as_ref() {
                    "amp" => '&',
                    "lt" => '<',
                    "gt" => '>',
                    "quot" => '"',
                    "apos" => '\'',
                    other => panic!("undeclared entity &{other};"),
                };
                text_buf.push(c);
            }
            Event::End(e) => {
                let n = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                let parent = path.get(path.len().wrapping_sub(2)).cloned().unwrap_or_default();
                let in_line = path.iter().any(|p| p == "LineString");
                let t = std::mem::take(&mut text_buf);
                match n.as_str() {
                    "name" if parent == "Document" => kml.name = t,
                    "coordinates" if in_line => kml.line_coordinates = t.split_whitespace().map(String::from).collect(),
                    "coordinates" if parent == "Point" => kml.point_coordinates.push(t),
                    "styleUrl" if path.iter().any(|p| p == "Folder") => kml.point_styles.push(t),
                    "when" => kml.when.push(t),
                    _ => {}
                }
                path.pop();
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert!(path.is_empty(), "unclosed elements {path:?}");
    kml
}

fn lon_lat_h(c: &str) -> [f64; 3] {
    let v: Vec<f64> = c.trim().split(',').map(|x| x.parse().unwrap()).collect();
    assert_eq!(v.len(), 3, "{c}");
    [v[0], v[1], v[2]]
}

#[test]
fn kml_parses_back_with_the_track_the_points_and_an_escaped_name() {
    let rows = drive(12);
    let name = "run A&B <urban> \"canyon\" 'test' \u{1}\r\n";
    let opts = KmlOptions {
        name: name.into(),
        altitude: KmlAltitude::Absolute { undulation_m: -34.1 },
        gps_utc_offset_s: gps_utc_offset_s(rows[0].time),
        points: true,
    };
    let dir = scratch("kml");
    let path = dir.join("run.kml");
    kml::write_kml(&path, &rows, &opts).unwrap();
    let k = parse_kml(&std::fs::read_to_string(&path).unwrap());
    assert_eq!(k.root, "kml");
    assert_eq!(k.namespace, "http://www.opengis.net/kml/2.2");
    // The text comes back as given, the control character (not allowed in XML 1.0) as U+FFFD.
    assert_eq!(k.name, name.replace('\u{1}', "\u{FFFD}"));
    assert_eq!(k.placemarks, 1 + rows.len());
    assert_eq!(k.line_coordinates.len(), rows.len());
    for (c, r) in k.line_coordinates.iter().zip(&rows) {
        let [lon, lat, alt] = lon_lat_h(c);
        // 9 decimals: half a digit, plus the f64 conversion.
        assert!((lat - r.position.lat_rad.to_degrees()).abs() <= 0.5e-9 + 1e-12);
        assert!((lon - r.position.lon_rad.to_degrees()).abs() <= 0.5e-9 + 1e-12);
        // Absolute altitude is above the geoid: h - N.
        assert!((alt - (39.9 + 34.1)).abs() <= 0.5e-4 + 1e-9, "{alt}");
    }
    let expect: Vec<String> = rows.iter().map(|r| format!("#{}", kml::style_id(r.status))).collect();
    assert_eq!(k.point_styles, expect);
    assert_eq!(k.point_styles.iter().collect::<BTreeSet<_>>().len(), 3);
    assert_eq!(k.point_coordinates.len(), rows.len());
    // GPS week 1485, 152 200 s is Monday 2008-06-23 18:16:40 GPST; 14 leap seconds then.
    assert_eq!(k.when[0], "2008-06-23T18:16:26.000Z");
    assert_eq!(k.when[11], "2008-06-23T18:16:27.100Z");
}

proptest! {
    /// Any document name survives the XML: it parses back as given, with the control characters XML 1.0
    /// cannot hold replaced by U+FFFD.
    #[test]
    fn any_kml_name_parses_back(name in "\\PC*|[\\x00-\\x7f]{0,40}") {
        let opts = KmlOptions { name: name.clone(), ..KmlOptions::default() };
        let k = parse_kml(&kml::to_kml_string(&drive(2), &opts).unwrap());
        let expect: String = name
            .chars()
            .map(|c| {
                let forbidden = (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r');
                if forbidden || c == '\u{FFFE}' || c == '\u{FFFF}' { '\u{FFFD}' } else { c }
            })
            .collect();
        prop_assert_eq!(k.name, expect);
    }
}

#[test]
fn kml_of_one_row_has_no_line_string_and_stays_valid() {
    let rows = drive(3);
    let text = kml::to_kml_string(&rows[..1], &KmlOptions::default()).unwrap();
    let k = parse_kml(&text);
    assert!(k.line_coordinates.is_empty());
    assert_eq!(k.placemarks, 1);
    let text = kml::to_kml_string(&[], &KmlOptions::default()).unwrap();
    assert_eq!(parse_kml(&text).placemarks, 0);
}

// ------------------------------------------------------------------------------------------------ GeoJSON

#[test]
fn geojson_track_and_points_parse_back_with_nulls() {
    let rows = drive(10);
    let dir = scratch("geojson");
    let path = dir.join("track.geojson");
    geojson::write_track(&path, &rows).unwrap();
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["type"], "FeatureCollection");
    let f = &v["features"][0];
    assert_eq!(f["geometry"]["type"], "LineString");
    let coords = f["geometry"]["coordinates"].as_array().unwrap();
    assert_eq!(coords.len(), rows.len());
    for (c, r) in coords.iter().zip(&rows) {
        let lon = c[0].as_f64().unwrap();
        let lat = c[1].as_f64().unwrap();
        // Rounded to 1e-9 deg: half of that, plus the conversion.
        assert!((lat - r.position.lat_rad.to_degrees()).abs() <= 0.5e-9 + 1e-12);
        assert!((lon - r.position.lon_rad.to_degrees()).abs() <= 0.5e-9 + 1e-12);
        assert!((c[2].as_f64().unwrap() - 39.9).abs() <= 0.5e-4);
    }
    let p = &f["properties"];
    assert_eq!(p["epochs"], 10);
    assert_eq!(p["start_gps_week"], 1485);
    assert_eq!(p["end_gps_sow_s"].as_f64().unwrap(), 152_200.9);
    assert_eq!(
        [&p["epochs_aligning"], &p["epochs_9_state"], &p["epochs_full"]].map(|x| x.as_u64().unwrap()),
        [4, 3, 3]
    );
    // One row: no line (RFC 7946 needs two positions), null geometry.
    let one = geojson::track(&rows[..1]);
    assert_eq!(one["features"][0]["geometry"], Value::Null);
    assert_eq!(geojson::track(&[])["features"][0]["properties"]["start_gps_week"], Value::Null);

    // Points with properties: NaN and infinities become null, strings are escaped by serde_json.
    let mut props = Map::new();
    props.insert("end_error_n_m".into(), geojson::number(0.41));
    props.insert("sigma_u_m".into(), geojson::number(f64::NAN));
    props.insert("drift_e_m".into(), geojson::number(f64::NEG_INFINITY));
    props.insert("label".into(), Value::from("outage \"7\"\n"));
    let pts = [PointFeature { position: rows[3].position, properties: props }];
    let path = dir.join("outages.geojson");
    geojson::write_points(&path, &pts).unwrap();
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let f = &v["features"][0];
    assert_eq!(f["geometry"]["type"], "Point");
    assert_eq!(f["properties"]["end_error_n_m"], 0.41);
    assert_eq!(f["properties"]["sigma_u_m"], Value::Null);
    assert_eq!(f["properties"]["drift_e_m"], Value::Null);
    assert_eq!(f["properties"]["label"], "outage \"7\"\n");
    // A point that is not finite is an error naming it, and the previous file stays.
    let before = std::fs::read_to_string(&path).unwrap();
    let mut bad = pts.clone();
    bad[0].position.height_m = f64::NAN;
    let e = geojson::write_points(&path, &bad).unwrap_err().to_string();
    assert!(e.contains("outages.geojson") && e.contains("point 0"), "{e}");
    assert_eq!(std::fs::read_to_string(&path).unwrap(), before);
}

// ------------------------------------------------------------------------------------------------ NMEA

#[test]
fn checksum_matches_the_published_sentences() {
    // The GGA and RMC examples of the NMEA 0183 literature (gpsd's "NMEA Revealed" and the NMEA manual),
    // with their printed checksums.
    for (s, cs) in [
        ("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47", 0x47),
        ("$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A", 0x6A),
    ] {
        let body = &s[1..s.len() - 3];
        assert_eq!(nmea::checksum(body), cs, "{s}");
        assert!(nmea::has_valid_checksum(s));
        let damaged = s.replacen("4807", "4808", 1);
        assert!(!nmea::has_valid_checksum(&damaged));
    }
    assert!(!nmea::has_valid_checksum("GPGGA,1*00"));
    assert!(!nmea::has_valid_checksum("$GPGGA,1"));
}

/// Decode `ddmm.mmmmmmm,H` back to signed degrees.
fn nmea_angle(v: &str, hemi: &str, deg_digits: usize) -> f64 {
    let d: f64 = v[..deg_digits].parse().unwrap();
    let m: f64 = v[deg_digits..].parse().unwrap();
    assert!(m < 60.0, "{v}");
    let a = d + m / 60.0;
    if hemi == "S" || hemi == "W" { -a } else { a }
}

fn fields(sentence: &str) -> Vec<String> {
    assert!(sentence.ends_with("\r\n"), "{sentence:?}");
    assert!(nmea::has_valid_checksum(sentence), "{sentence}");
    let body = &sentence[1..sentence.len() - 5];
    body.split(',').map(String::from).collect()
}

#[test]
fn gga_and_rmc_carry_utc_position_speed_and_course() {
    // GPS week 2000 starts 2018-05-06 00:00:00 GPST: minus 18 s it is still 2018-05-05 in UTC.
    let t = GpsTime::from_week_sow(2000, 0.004).unwrap();
    let mut row = row_at(t, -33.8688, 151.2093, 58.0, FilterStatus::Full);
    row.vel_ned_mps = Vector3::new(3.0, -4.0, 0.0);
    let opts = NmeaOptions { undulation_m: 22.5, ..NmeaOptions::default() };
    let gga = fields(&nmea::gga(&row, &opts).unwrap());
    assert_eq!(gga[0], "GPGGA");
    assert_eq!(gga[1], "235942.00");
    assert!((nmea_angle(&gga[2], &gga[3], 2) + 33.8688).abs() < 1e-9);
    assert!((nmea_angle(&gga[4], &gga[5], 3) - 151.2093).abs() < 1e-9);
    assert_eq!(gga[6], "5");
    assert_eq!((gga[7].as_str(), gga[8].as_str()), ("", ""));
    assert_eq!((gga[9].as_str(), gga[10].as_str(), gga[11].as_str()), ("35.500", "M", "22.500"));
    assert_eq!(gga.len(), 15);
    let rmc = fields(&nmea::rmc(&row, &opts).unwrap());
    assert_eq!((rmc[0].as_str(), rmc[1].as_str(), rmc[2].as_str()), ("GPRMC", "235942.00", "A"));
    // 5 m/s is 9.719 kn; atan2(-4, 3) is 306.87 deg true.
    assert_eq!((rmc[7].as_str(), rmc[8].as_str(), rmc[9].as_str()), ("9.719", "306.87", "050518"));
    assert_eq!(rmc[12], "F");
    // Aligning: quality 0, RMC void, mode N; at rest no course.
    row.status = FilterStatus::Aligning;
    row.vel_ned_mps = Vector3::zeros();
    assert_eq!(fields(&nmea::gga(&row, &opts).unwrap())[6], "0");
    let rmc = fields(&nmea::rmc(&row, &opts).unwrap());
    assert_eq!((rmc[2].as_str(), rmc[8].as_str(), rmc[12].as_str()), ("V", "", "N"));
    // The leap seconds are a parameter: 2016 data needs 17.
    let t = GpsTime::from_week_sow(1905, 486_000.25).unwrap();
    let row = row_at(t, 35.0, 139.0, 50.0, FilterStatus::NineState);
    let opts = NmeaOptions { gps_utc_offset_s: gps_utc_offset_s(t), ..NmeaOptions::default() };
    assert_eq!(opts.gps_utc_offset_s, 17);
    let gga = fields(&nmea::gga(&row, &opts).unwrap());
    assert_eq!((gga[1].as_str(), gga[6].as_str()), ("145943.25", "1"));
}

#[test]
fn nmea_file_has_two_sentences_a_row_and_refuses_bad_options() {
    let rows = drive(6);
    let dir = scratch("nmea");
    let path = dir.join("run.nmea");
    nmea::write_nmea(&path, &rows, &NmeaOptions::default()).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let sentences: Vec<&str> = text.split_inclusive("\r\n").collect();
    assert_eq!(sentences.len(), 12);
    for (k, s) in sentences.iter().enumerate() {
        let f = fields(s);
        assert_eq!(f[0], if k % 2 == 0 { "GPGGA" } else { "GPRMC" });
    }
    let bad = NmeaOptions { gps_utc_offset_s: -18, ..NmeaOptions::default() };
    assert!(nmea::write_nmea(&path, &rows, &bad).unwrap_err().to_string().contains("-18"));
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
}

proptest! {
    /// Any position decodes back from GGA to within half a unit of the 7th decimal of a minute
    /// (0.5e-7 / 60 deg, 0.1 mm), minutes stay below 60 (no rounding carry printed as 60), every sentence
    /// carries a valid checksum and fits NMEA's 82 characters (heights over the readers' whole range,
    /// horizontal speeds up to 513 m/s).
    #[test]
    fn gga_position_round_trips(
        lat in -90.0..=90.0f64,
        lon in -180.0..180.0f64,
        ns in 0i64..(3000 * 604_800 * NS),
        h in -1000.0..100_000.0f64,
        undulation_m in -200.0..200.0f64,
        v in prop::array::uniform2(-363.0..363.0f64),
    ) {
        let mut row = row_at(GpsTime::from_nanos(ns), lat, lon, h, FilterStatus::Full);
        row.vel_ned_mps = Vector3::new(v[0], v[1], 0.0);
        let opts = NmeaOptions { undulation_m, ..NmeaOptions::default() };
        let gga_text = nmea::gga(&row, &opts).unwrap();
        let rmc_text = nmea::rmc(&row, &opts).unwrap();
        // NMEA 0183: at most 82 characters from `$` to `<LF>`.
        prop_assert!(gga_text.len() <= 82 && rmc_text.len() <= 82, "{gga_text}{rmc_text}");
        let gga = fields(&gga_text);
        let tol = 0.5e-7 / 60.0 + 1e-12;
        prop_assert!((nmea_angle(&gga[2], &gga[3], 2) - lat).abs() <= tol, "{lat} {:?}", gga);
        prop_assert!((nmea_angle(&gga[4], &gga[5], 3) - lon).abs() <= tol, "{lon} {:?}", gga);
        let hms = &gga[1];
        prop_assert!(hms[..2].parse::<u32>().unwrap() < 24 && hms[2..4].parse::<u32>().unwrap() < 60);
        prop_assert!(hms[4..6].parse::<u32>().unwrap() < 60);
    }
}

#[test]
fn minutes_that_round_up_carry_into_the_degrees() {
    // 44 deg 59.99999996 min rounds to 45 deg 00.0000000 min, not 44 deg 60.0000000 min.
    let row =
        row_at(GpsTime::EPOCH, 44.0 + 59.999_999_96 / 60.0, -(10.0 + 59.999_999_99 / 60.0), 0.0, FilterStatus::Full);
    let gga = fields(&nmea::gga(&row, &NmeaOptions::default()).unwrap());
    assert_eq!((gga[2].as_str(), gga[3].as_str()), ("4500.0000000", "N"));
    assert_eq!((gga[4].as_str(), gga[5].as_str()), ("01100.0000000", "W"));
}

// ------------------------------------------------------------------------------------------------ decimation

#[test]
fn decimation_is_exact_on_the_nanosecond_grid() {
    // 1 kHz rows over 10 s: a 1 ms grid keeps every row, 3 ms every third, 0.1 s every hundredth, 1 s
    // the whole seconds. A floating-point remainder (t mod 0.001 on f64 seconds of week) loses rows here.
    let t0 = GpsTime::from_week_sow(2374, 243_261.0).unwrap();
    let rows: Vec<SolutionRow> =
        (0..10_000).map(|k| row_at(t0.add_nanos(k * 1_000_000), 44.0, -76.0, 80.0, FilterStatus::Full)).collect();
    assert_eq!(decimate(&rows, 0.001).unwrap().len(), 10_000);
    let third = decimate(&rows, 0.003).unwrap();
    assert!(third.iter().all(|r| r.time.as_nanos() % 3_000_000 == 0));
    assert_eq!(decimate(&rows, 0.1).unwrap().len(), 100);
    let whole = decimate(&rows, 1.0).unwrap();
    assert_eq!(whole.len(), 10);
    assert!(whole.iter().all(|r| r.time.as_nanos() % NS == 0));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-10, 1e7] {
        let e = decimate(&rows, bad).unwrap_err().to_string();
        assert!(e.contains("every_s"), "{e}");
    }
}

proptest! {
    /// For any increasing times and any step: the kept rows are input rows in order, one per grid interval
    /// that holds input rows, each the first row of its interval.
    #[test]
    fn decimation_keeps_the_first_row_of_each_interval(
        start in 0i64..(2000 * 604_800 * NS),
        steps in prop::collection::vec(1i64..300_000_000, 0..300),
        every_ns in 1i64..2_000_000_000,
    ) {
        let mut t = start;
        let times: Vec<GpsTime> = steps.iter().map(|d| { t += d; GpsTime::from_nanos(t) }).collect();
        let every_s = every_ns as f64 * 1e-9;
        let kept = decimate_by(&times, every_s, |t| *t).unwrap();
        let step = (every_s * 1e9).round() as i64;
        let intervals: BTreeSet<i64> = times.iter().map(|t| t.as_nanos().div_euclid(step)).collect();
        prop_assert_eq!(kept.len(), intervals.len());
        for w in kept.windows(2) {
            prop_assert!(w[0].as_nanos().div_euclid(step) < w[1].as_nanos().div_euclid(step));
        }
        for k in &kept {
            let i = k.as_nanos().div_euclid(step);
            let first = times.iter().find(|t| t.as_nanos().div_euclid(step) == i).unwrap();
            prop_assert_eq!(*k, first);
        }
    }
}

// ------------------------------------------------------------------------------------------------ real data

/// drive_0708's RTKLIB solution (2197 epochs at 4 Hz, RTK fixed and float) as solution rows, decimated to
/// 1 Hz and written in every format: the `.pos` reads back through the RTKLIB reader to the printed
/// precision, the KML parses, the GeoJSON has one position per row, every NMEA sentence has its checksum.
#[test]
fn drive0708_solution_in_every_format() {
    let Some(data) = data_dir() else { return };
    let src = data.join("rtklibexplorer-gnss-imu/drive_0708/gnss_1934_sf.pos");
    let fixes = rtklib::read_pos(&src, HeightDatum::Msl { undulation_m: -17.0 }).unwrap();
    let rows: Vec<SolutionRow> = fixes
        .iter()
        .map(|f| SolutionRow {
            time: f.time,
            position: f.position,
            vel_ned_mps: f.vel_ned_mps.unwrap(),
            euler: Euler::from_degrees(0.0, 0.0, 0.0),
            sigma_pos_ned_m: f.sigma_ned_m,
            sigma_vel_ned_mps: f.sigma_vel_ned_mps.unwrap(),
            sigma_euler_rad: Vector3::repeat(f64::NAN),
            status: if f.quality == Some(1) { FilterStatus::Full } else { FilterStatus::NineState },
            gyro_bias_radps: Vector3::repeat(f64::NAN),
            accel_bias_mps2: Vector3::repeat(f64::NAN),
        })
        .collect();
    // 4 Hz epochs at .249/.499/.749/.999 s from 243258.499 to 243807.499 without a gap: one row for each
    // of the 550 whole seconds touched, the first (243258.499) and then the first after each second (.249).
    let one_hz = decimate(&rows, 1.0).unwrap();
    assert_eq!(one_hz.len(), 550);
    assert!(one_hz[1..].iter().all(|r| r.time.as_nanos().rem_euclid(NS) == 249_000_000));
    let dir = scratch("drive0708-writers");
    let pos = dir.join("drive.pos");
    rtklib_pos::write_pos(&pos, &one_hz, &PosOptions::default()).unwrap();
    let back = rtklib::read_pos(&pos, HeightDatum::Ellipsoid).unwrap();
    assert_eq!(back.len(), one_hz.len());
    for (f, r) in back.iter().zip(&one_hz) {
        assert_eq!(f.time, r.time); // the file's times are whole milliseconds
        // Printed precision: 0.5e-9 deg, 0.05 mm (plus f64 conversion).
        assert!((f.position.lat_rad - r.position.lat_rad).to_degrees().abs() <= 0.5e-9 + 1e-12);
        assert!((f.position.lon_rad - r.position.lon_rad).to_degrees().abs() <= 0.5e-9 + 1e-12);
        assert!((f.position.height_m - r.position.height_m).abs() <= 0.5e-4 + 1e-9);
    }
    let kml_text = kml::to_kml_string(&one_hz, &KmlOptions::default()).unwrap();
    let k = parse_kml(&kml_text);
    assert_eq!((k.line_coordinates.len(), k.point_coordinates.len()), (one_hz.len(), one_hz.len()));
    let track = geojson::track(&one_hz);
    assert_eq!(track["features"][0]["geometry"]["coordinates"].as_array().unwrap().len(), one_hz.len());
    let mut out = Vec::new();
    nmea::write_nmea_to(&mut out, &dir.join("drive.nmea"), &one_hz, &NmeaOptions::default()).unwrap();
    let text = String::from_utf8(out).unwrap();
    let sentences: Vec<&str> = text.split_inclusive("\r\n").collect();
    assert_eq!(sentences.len(), 2 * one_hz.len());
    assert!(sentences.iter().all(|s| nmea::has_valid_checksum(s)));
}
