//! Hand-written RINEX 3 / 2.11 / Compact RINEX / navigation snippets: what the readers return, and the
//! errors (file, line, field) for truncated, non-numeric, backwards and duplicated records.

use gins_rinex::{EpochFlag, Error, SignalChoice, SlipOptions, parse_nav, parse_obs, read_obs, to_obs_epochs};
use gnss_obs::{GnssSystem, SvId};

fn field(v: Option<f64>, lli: char, ssi: char) -> String {
    match v {
        Some(x) => format!("{x:14.3}{lli}{ssi}"),
        None => format!("{:14}{lli}{ssi}", ""),
    }
}

fn label(text: &str, label: &str) -> String {
    format!("{text:<60}{label}\n")
}

const V3_HEADER: &str = r"     3.05           OBSERVATION DATA    G (GPS)             RINEX VERSION / TYPE
TEST                                                        MARKER NAME
  1202434.1303   252632.2212  6237772.4351                  APPROX POSITION XYZ
        0.0000        0.0000        0.0000                  ANTENNA: DELTA H/E/N
G    4 C1C L1C D1C S1C                                      SYS / # / OBS TYPES
    30.000                                                  INTERVAL
  2024     5     3     2     0    0.0000000     GPS         TIME OF FIRST OBS
                                                            END OF HEADER
";

fn v3_epoch(sec: u32, flag: u8, sats: &[(&str, [f64; 4], char)]) -> String {
    let mut s = format!("> 2024 05 03 02 {:02} {:10.7}  {flag}{:3}\n", sec / 60, (sec % 60) as f64, sats.len());
    for (sv, v, lli) in sats {
        s += sv;
        s += &field(Some(v[0]), ' ', ' ');
        s += &field(Some(v[1]), *lli, '8');
        s += &field(if v[2] == 0.0 { None } else { Some(v[2]) }, ' ', ' ');
        s += &field(Some(v[3]), ' ', ' ');
        s += "\n";
    }
    s
}

/// Three epochs of G15 (real values of NYA1 at 02:00 on 2024-05-03) and G08.
fn v3_file() -> String {
    let mut s = V3_HEADER.to_string();
    s += &v3_epoch(
        0,
        0,
        &[
            ("G15", [21068631.766, 110716535.460, -1342.074, 50.0], ' '),
            ("G08", [23084797.812, 121311450.938, 0.0, 42.7], ' '),
        ],
    );
    s += &v3_epoch(30, 0, &[("G15", [21076355.562, 110757123.450, -1363.773, 49.9], ' ')]);
    s += &v3_epoch(60, 0, &[("G15", [21084142.000, 110798047.000, -1385.000, 49.8], '1')]);
    s
}

#[test]
fn rinex3_snippet() {
    let f = parse_obs(&v3_file(), "a.rnx").unwrap();
    assert_eq!(f.header.version, 3.05);
    assert_eq!(f.header.marker_name, "TEST");
    assert_eq!(f.header.types(GnssSystem::Gps), ["C1C", "L1C", "D1C", "S1C"]);
    assert_eq!(f.header.interval_s, Some(30.0));
    assert_eq!(f.epochs.len(), 3);
    assert_eq!(f.epochs[1].time - f.epochs[0].time, 30.0);
    let g15 = &f.epochs[0].sats[0];
    assert_eq!(g15.sat, SvId::gps(15).unwrap());
    let l1 = g15.values[1].unwrap();
    assert_eq!((l1.value, l1.lli, l1.ssi), (110716535.460, 0, 8));
    // a blank Doppler is missing
    assert_eq!(f.epochs[0].sats[1].values[2], None);
    assert_eq!(f.epochs[2].sats[0].values[1].unwrap().lli, 1);
    assert_eq!(f.epochs[2].flag, EpochFlag::Ok);
}

#[test]
fn rinex2_snippet_with_continuation_lines() {
    // six types: two data lines per satellite; 13 satellites: a satellite-list continuation line
    let mut s = String::new();
    s += &label("     2.11           OBSERVATION DATA    G (GPS)", "RINEX VERSION / TYPE");
    s += &label("TEST", "MARKER NAME");
    s += &label("  1202434.1303   252632.2212  6237772.4351", "APPROX POSITION XYZ");
    s += &label("     6    L1    L2    C1    P2    S1    S2", "# / TYPES OF OBSERV");
    s += &label("", "END OF HEADER");
    let prns: Vec<u32> = (1..=13).collect();
    let list: String = prns.iter().map(|p| format!("G{p:02}")).collect();
    s += &format!(" 24  5  3  2  0  0.0000000  0{:3}{}\n", prns.len(), &list[..36]);
    s += &format!("{:32}{}\n", "", &list[36..]);
    for p in &prns {
        let base = 2.0e7 + *p as f64 * 1000.0;
        s += &format!(
            "{}{}{}{}{}\n",
            field(Some(base / 0.19), '1', '7'),
            field(Some(base / 0.244), ' ', '6'),
            field(Some(base), ' ', ' '),
            field(Some(base + 3.0), ' ', ' '),
            field(Some(45.0), ' ', ' ')
        );
        s += &format!("{}\n", field(Some(40.0), ' ', ' '));
    }
    let f = parse_obs(&s, "b.11o").unwrap();
    assert_eq!(f.header.types(GnssSystem::Gps), ["L1", "L2", "C1", "P2", "S1", "S2"]);
    assert_eq!(f.epochs.len(), 1);
    let e = &f.epochs[0];
    assert_eq!(e.sats.len(), 13);
    assert_eq!(e.sats[12].sat, SvId::gps(13).unwrap());
    assert_eq!(e.sats[12].values[2].unwrap().value, 2.0e7 + 13_000.0);
    assert_eq!(e.sats[12].values[5].unwrap().value, 40.0);
    assert_eq!(e.sats[0].values[0].unwrap().lli, 1);
    // 2024-05-03 02:00 GPST: GPS week 2312, 439200 s
    assert_eq!((e.time.week(), e.time.sow_s()), (2312, 439_200.0));
}

fn err(text: &str) -> Error {
    parse_obs(text, "bad.rnx").unwrap_err()
}

#[test]
fn non_numeric_field_names_line_and_field() {
    let text = v3_file().replacen("21076355.562", "21076355.5x2", 1);
    let e = err(&text);
    match &e {
        Error::Field { file, line, field, value, .. } => {
            assert_eq!((file.as_str(), *line), ("bad.rnx", 13));
            assert!(field.contains("observation value"), "{field}");
            assert_eq!(value, "21076355.5x2");
        }
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().starts_with("bad.rnx:13: observation value"), "{e}");
}

#[test]
fn truncated_records_are_errors() {
    // the file ends inside an epoch: the count says two satellites, one follows
    let full = v3_file();
    let cut: Vec<&str> = full.lines().collect();
    let text = cut[..10].join("\n");
    assert!(matches!(err(&text), Error::Truncated { line: 9, .. }), "{:?}", err(&text));
    // an epoch line cut before the satellite count
    let text = format!("{V3_HEADER}> 2024 05 03 02 00\n");
    match err(&text) {
        Error::Field { line: 9, field, .. } => assert!(field.contains("epoch second"), "{field}"),
        other => panic!("{other:?}"),
    }
    // a header without its end
    let text: String = V3_HEADER.lines().take(5).map(|l| format!("{l}\n")).collect();
    assert!(matches!(err(&text), Error::Truncated { expected: "END OF HEADER", .. }));
    // a header line cut inside the observation types: five declared, four on a line that holds 13
    let text = V3_HEADER.replace("G    4 C1C L1C D1C S1C  ", "G    5 C1C L1C D1C S1C  ");
    assert!(matches!(err(&text), Error::Field { line: 5, field: "SYS / # / OBS TYPES type", .. }), "{:?}", err(&text));
    // 14 declared, 13 on the line, and the next record is not the continuation
    let text = V3_HEADER.replace(
        "G    4 C1C L1C D1C S1C                                      SYS / # / OBS TYPES",
        "G   14 C1C L1C D1C S1C C2W L2W D2W S2W C2X L2X D2X S2X C5X  SYS / # / OBS TYPES",
    );
    assert!(matches!(err(&text), Error::Field { line: 6, field: "SYS / # / OBS TYPES", .. }), "{:?}", err(&text));
    // more observations on a line than declared
    let text = format!("{}{}\n", V3_HEADER, "> 2024 05 03 02 00  0.0000000  0  1")
        + &format!(
            "G15{}{}{}{}{}\n",
            field(Some(1.0e7), ' ', ' '),
            field(Some(1.0), ' ', ' '),
            field(Some(1.0), ' ', ' '),
            field(Some(1.0), ' ', ' '),
            field(Some(1.0), ' ', ' ')
        );
    assert!(matches!(err(&text), Error::Field { line: 10, field: "data record", .. }));
}

#[test]
fn epoch_going_backwards() {
    let mut text = V3_HEADER.to_string();
    text += &v3_epoch(30, 0, &[("G15", [2.1e7, 1.1e8, -1342.0, 50.0], ' ')]);
    text += &v3_epoch(0, 0, &[("G15", [2.1e7, 1.1e8, -1342.0, 50.0], ' ')]);
    match err(&text) {
        Error::EpochNotIncreasing { line, previous, this, .. } => {
            assert_eq!(line, 11);
            assert_eq!(previous - this, 30.0);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn duplicate_satellite() {
    let mut text = V3_HEADER.to_string();
    text +=
        &v3_epoch(0, 0, &[("G15", [2.1e7, 1.1e8, -1342.0, 50.0], ' '), ("G15", [2.1e7, 1.1e8, -1342.0, 50.0], ' ')]);
    match err(&text) {
        Error::DuplicateSatellite { line, sv, .. } => assert_eq!((line, sv.as_str()), (11, "G15")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn compact_rinex3_decodes_to_the_same_records() {
    // the first two epochs of `v3_file` written as CRX 3.0 by hand: arcs of order 3 started with `3&`,
    // then first differences in thousandths; the flags string (" 8 8") once, unchanged after
    let mut crx = String::new();
    crx += &label("3.0                 COMPACT RINEX FORMAT", "CRINEX VERS   / TYPE");
    crx += &label("RNX2CRX ver.4.1.0                       04-May-24 07:48", "CRINEX PROG / DATE");
    crx += V3_HEADER;
    crx += "> 2024  5  3  2  0  0.0000000  0  2      G15G08\n";
    crx += "\n";
    crx += "3&21068631766 3&110716535460 3&-1342074 3&50000    8\n";
    crx += "3&23084797812 3&121311450938  3&42700    8\n";
    crx += &format!("{:19}3{:14}1{:9}&&&\n", "", "", "");
    crx += "\n";
    crx += "7723796 40587990 -21699 -100\n";
    let f = parse_obs(&crx, "c.crx").unwrap();
    let plain = parse_obs(&v3_file(), "a.rnx").unwrap();
    assert_eq!(f.epochs.len(), 2);
    for k in 0..2 {
        assert_eq!(f.epochs[k].time, plain.epochs[k].time);
        let (a, b) = (&f.epochs[k].sats, &plain.epochs[k].sats);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert_eq!(x.sat, y.sat);
            for (u, v) in x.values.iter().zip(&y.values) {
                match (u, v) {
                    (Some(u), Some(v)) => {
                        assert!((u.value - v.value).abs() < 1e-6, "{} vs {}", u.value, v.value);
                        assert_eq!((u.lli, u.ssi), (v.lli, v.ssi));
                    }
                    (None, None) => {}
                    _ => panic!("epoch {k} {}: {u:?} vs {v:?}", x.sat),
                }
            }
        }
    }
    // a difference for an arc that was never started: error on that compressed line
    let bad = crx.replace("3&23084797812 3&121311450938", "3&23084797812 121311450938");
    match parse_obs(&bad, "c.crx").unwrap_err() {
        Error::Field { line: 14, field, .. } => assert_eq!(field, "compact RINEX difference"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn gzip_is_recognised_by_content() {
    use std::io::Write;
    let dir = std::env::temp_dir().join(format!("gins-rinex-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("no-extension");
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(v3_file().as_bytes()).unwrap();
    std::fs::write(&path, gz.finish().unwrap()).unwrap();
    let f = read_obs(&path).unwrap();
    assert_eq!(f.epochs.len(), 3);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(matches!(read_obs(dir.join("missing")), Err(Error::Io { .. })));
}

const NAV3: &str = r"     3.05           N: GNSS NAV DATA    G: GPS              RINEX VERSION / TYPE
                                                            END OF HEADER
G15 2024 05 03 02 00 00 1.548686996102E-04 4.092726157978E-12 0.000000000000E+00
     8.700000000000E+01-7.940625000000E+01 5.559874448230E-09 6.274489069655E-01
    -3.954395651817E-06 1.554453372955E-02 5.695968866348E-06 5.153642282486E+03
     4.392000000000E+05-1.844018697739E-07-1.820014657636E+00-2.980232238770E-08
     9.348261370666E-01 2.626250000000E+02 1.306212045729E+00-8.908585364053E-09
    -3.107272287506E-10 1.000000000000E+00 2.312000000000E+03 0.000000000000E+00
     2.000000000000E+00 0.000000000000E+00-1.024454832077E-08 8.700000000000E+01
     4.320180000000E+05 4.000000000000E+00
";

/// The same record in RINEX 2 layout (`D` exponents, 3-column indent).
fn nav2() -> String {
    let mut s = label("     2.10           N: GPS NAV DATA", "RINEX VERSION / TYPE");
    s += &label("", "END OF HEADER");
    let mut lines = NAV3.lines().skip(2);
    let first = lines.next().unwrap();
    s += &format!("15 24  5  3  2  0  0.0{}\n", first[23..].replace('E', "D"));
    for l in lines {
        s += &format!("   {}\n", l[4..].replace('E', "D"));
    }
    s
}

#[test]
fn navigation_rinex3_and_rinex2_agree() {
    let a = parse_nav(NAV3, "a.nav").unwrap();
    let b = parse_nav(&nav2(), "b.nav").unwrap();
    assert_eq!(a.ephemerides.len(), 1);
    assert_eq!(a.ephemerides, b.ephemerides);
    let e = &a.ephemerides[0];
    assert_eq!((e.prn, e.iode, e.iodc, e.health), (15, 87, 87, 0));
    assert_eq!((e.toe.week(), e.toe.sow_s()), (2312, 439_200.0));
    assert_eq!(e.toe, e.toc);
    assert_eq!(e.fit_interval_s, 4.0 * 3600.0);
    assert_eq!(e.sqrt_a_sqrtm, 5.153642282486e3);
    assert_eq!(e.tgd_s, -1.024454832077e-8);
}

#[test]
fn navigation_errors() {
    let bad = NAV3.replace("5.153642282486E+03", "5.15364228x486E+03");
    match parse_nav(&bad, "a.nav").unwrap_err() {
        Error::Field { line: 5, field, .. } => assert_eq!(field, "sqrt(A)"),
        other => panic!("{other:?}"),
    }
    let cut: String = NAV3.lines().take(7).map(|l| format!("{l}\n")).collect();
    assert!(matches!(parse_nav(&cut, "a.nav"), Err(Error::Truncated { .. })));
    // an eccentricity no orbit has
    let bad = NAV3.replace(" 1.554453372955E-02", " 1.554453372955E+00");
    assert!(matches!(parse_nav(&bad, "a.nav"), Err(Error::Field { .. })));
}

#[test]
fn slips_from_the_loss_of_lock_flag_and_gaps() {
    let obs = parse_obs(&v3_file(), "a.rnx").unwrap();
    let nav = parse_nav(NAV3, "a.nav").unwrap().ephemeris_set().unwrap();
    let conv = to_obs_epochs(&obs, &nav, &SignalChoice::gps_l1ca(), &SlipOptions::default()).unwrap();
    let g15 = SvId::gps(15).unwrap();
    let c = conv.slips[&g15];
    // the LLI on the third epoch breaks the arc: two arcs, one slip, lock time back to 0
    assert_eq!((c.epochs, c.arcs, c.loss_of_lock, c.gap), (3, 2, 1, 0));
    let locks: Vec<f64> = conv.epochs.iter().map(|e| e.epoch.sats[0].lock_time_s).collect();
    assert_eq!(locks, vec![0.0, 30.0, 0.0]);
    // G08 has no ephemeris in this navigation file: counted, not dropped silently
    assert_eq!(conv.rejected[&SvId::gps(8).unwrap()].no_ephemeris, 1);
    // a gap: G15 missing from the middle epoch
    let mut text = V3_HEADER.to_string();
    text += &v3_epoch(0, 0, &[("G15", [21068631.766, 110716535.460, -1342.074, 50.0], ' ')]);
    text += &v3_epoch(30, 0, &[("G08", [23084797.812, 121311450.938, 0.0, 42.7], ' ')]);
    text += &v3_epoch(60, 0, &[("G15", [21084142.000, 110798047.000, -1385.000, 49.8], ' ')]);
    let obs = parse_obs(&text, "g.rnx").unwrap();
    let conv = to_obs_epochs(&obs, &nav, &SignalChoice::gps_l1ca(), &SlipOptions::default()).unwrap();
    assert_eq!((conv.slips[&g15].gap, conv.slips[&g15].arcs), (1, 2));
    // a signal the file does not have
    let mut l2 = SignalChoice::gps_l1ca();
    l2.phase = vec!["L2W".into()];
    assert!(matches!(to_obs_epochs(&obs, &nav, &l2, &SlipOptions::default()), Err(Error::MissingSignal { .. })));
}

fn crx_file() -> String {
    let mut crx = String::new();
    crx += &label("3.0                 COMPACT RINEX FORMAT", "CRINEX VERS   / TYPE");
    crx += &label("RNX2CRX ver.4.1.0                       04-May-24 07:48", "CRINEX PROG / DATE");
    crx += V3_HEADER;
    crx += "> 2024  5  3  2  0  0.0000000  0  2      G15G08\n\n";
    crx += "3&21068631766 3&110716535460 3&-1342074 3&50000    8\n";
    crx += "3&23084797812 3&121311450938  3&42700    8\n";
    crx += &format!("{:19}3{:14}1{:9}&&&\n\n", "", "", "");
    crx += "7723796 40587990 -21699 -100\n";
    crx
}

proptest::proptest! {
    // Any corruption of a file gives records or an error, never a panic.
    #[test]
    fn corrupted_files_never_panic(pos in 0usize..4000, byte in proptest::prelude::any::<u8>(), which in 0usize..3, cut in 0usize..4000) {
        let base = match which { 0 => v3_file(), 1 => crx_file(), _ => NAV3.to_string() };
        let mut bytes = base.into_bytes();
        if !bytes.is_empty() {
            let p = pos % bytes.len();
            bytes[p] = byte;
            bytes.truncate(cut.max(p + 1));
        }
        let text = String::from_utf8_lossy(&bytes);
        if which == 2 {
            let _ = parse_nav(&text, "p.nav");
        } else if let Ok(f) = parse_obs(&text, "p.rnx") {
            if let Ok(nav) = parse_nav(NAV3, "a.nav").and_then(|n| n.ephemeris_set()) {
                let _ = to_obs_epochs(&f, &nav, &SignalChoice::gps_l1ca(), &SlipOptions::default());
            }
        }
    }
}

#[test]
fn compact_rinex1_decodes_to_the_same_records() {
    // RINEX 2.11 with four types, two epochs, plain and as CRX 1.0 (epoch line with every satellite on
    // one line, `&` in column 1 starting it afresh)
    let mut head = String::new();
    head += &label("     2.11           OBSERVATION DATA    G (GPS)", "RINEX VERSION / TYPE");
    head += &label("     4    C1    L1    D1    S1", "# / TYPES OF OBSERV");
    head += &label("", "END OF HEADER");
    let mut plain = head.clone();
    plain += " 24  5  3  2  0  0.0000000  0  2G15G08\n";
    plain += &format!(
        "{}{}{}{}\n",
        field(Some(21068631.766), ' ', ' '),
        field(Some(110716535.460), ' ', '8'),
        field(Some(-1342.074), ' ', ' '),
        field(Some(50.0), ' ', ' ')
    );
    plain += &format!(
        "{}{}{}{}\n",
        field(Some(23084797.812), ' ', ' '),
        field(Some(121311450.938), ' ', '8'),
        field(None, ' ', ' '),
        field(Some(42.7), ' ', ' ')
    );
    plain += " 24  5  3  2  0 30.0000000  0  1G15\n";
    plain += &format!(
        "{}{}{}{}\n",
        field(Some(21076355.562), ' ', ' '),
        field(Some(110757123.450), '1', '8'),
        field(Some(-1363.773), ' ', ' '),
        field(Some(49.9), ' ', ' ')
    );
    let mut crx = label("1.0                 COMPACT RINEX FORMAT", "CRINEX VERS   / TYPE");
    crx += &label("RNX2CRX ver.4.1.0                       04-May-24 07:48", "CRINEX PROG / DATE");
    crx += &head;
    crx += "&24  5  3  2  0  0.0000000  0  2G15G08\n\n";
    crx += "3&21068631766 3&110716535460 3&-1342074 3&50000    8\n";
    crx += "3&23084797812 3&121311450938  3&42700    8\n";
    crx += &format!("{:16}3{:14}1{:3}&&&\n\n", "", "", "");
    crx += "7723796 40587990 -21699 -100   1\n";
    let a = parse_obs(&plain, "p.11o").unwrap();
    let b = parse_obs(&crx, "p.11d").unwrap();
    assert_eq!(b.header.compact, Some(gins_rinex::CrxVersion::V1));
    assert_eq!(a.epochs.len(), 2);
    assert_eq!(a.epochs.len(), b.epochs.len());
    for (x, y) in a.epochs.iter().zip(&b.epochs) {
        assert_eq!(x.time, y.time);
        assert_eq!(x.sats.len(), y.sats.len());
        for (s, t) in x.sats.iter().zip(&y.sats) {
            assert_eq!(s.sat, t.sat);
            for (u, v) in s.values.iter().zip(&t.values) {
                match (u, v) {
                    (Some(u), Some(v)) => {
                        assert!((u.value - v.value).abs() < 1e-6);
                        assert_eq!((u.lli, u.ssi), (v.lli, v.ssi));
                    }
                    (None, None) => {}
                    _ => panic!("{}: {u:?} vs {v:?}", s.sat),
                }
            }
        }
    }
    assert_eq!(b.epochs[1].sats[0].values[1].unwrap().lli, 1);
}
