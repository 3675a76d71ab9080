//! A KML 2.2 writer: the solution as a track for Google Earth, QGIS, Marble and other map viewers.
//!
//! ## Document
//! One `Document` (its `name` from [`KmlOptions::name`], escaped) holding:
//! - a `Placemark` with a `LineString` of every row, in order (left out for fewer than two rows: a KML line
//!   string needs two points);
//! - a `Folder` "epochs" with a `Placemark` `Point` per row, styled by the filter status: **red** `aligning`,
//!   **yellow** `9-state`, **green** `full` (styles `#aligning`, `#nine-state`, `#full`), with a `TimeStamp`
//!   in **UTC** (GPS time minus [`KmlOptions::gps_utc_offset_s`], default [`crate::GPS_UTC_OFFSET_S`]: a
//!   viewer's time slider runs in UTC) and a description giving the GPS time, the status and the sigmas.
//!
//! Coordinates are `lon,lat,alt`, degrees WGS84 with 9 decimals (0.1 mm), then the altitude per
//! [`KmlAltitude`]: KML's `absolute` altitudes are above **mean sea level** (the viewers' geoid), while a gins
//! row carries the ellipsoidal height, so an absolute track needs the geoid undulation `N` and is written
//! at `h - N`; the default clamps the track to the ground and writes `h` for reference only.
//!
//! Every text the caller supplies goes through [`escape`] (`& < > " '`), so a name like `A&B <test>` cannot
//! break the XML. Write a decimated solution ([`crate::decimate`]): viewers slow down past some 10^4 points.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::calendar::{GPS_UTC_OFFSET_S, civil};
use crate::fixed::fixed;
use crate::rtklib_pos::check_position;
use crate::{AtomicFile, Error, FilterStatus, SolutionRow};

/// How the altitudes of the track are given to the viewer.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum KmlAltitude {
    /// `clampToGround`: the viewer draws the track on its terrain; the altitude written is the ellipsoidal
    /// height and is ignored (the default: right whatever the geoid).
    #[default]
    ClampToGround,
    /// `absolute`: altitude above mean sea level, written as `h - undulation_m`.
    Absolute {
        /// Geoid undulation `N` (geoid above ellipsoid), m.
        undulation_m: f64,
    },
}

/// What the KML writer writes.
#[derive(Clone, Debug, PartialEq)]
pub struct KmlOptions {
    /// The document's name (any text: it is escaped).
    pub name: String,
    /// How altitudes are given.
    pub altitude: KmlAltitude,
    /// GPS time minus UTC for the time stamps, s.
    pub gps_utc_offset_s: i64,
    /// Write a point per row (default `true`); `false` writes the line string alone.
    pub points: bool,
}

impl Default for KmlOptions {
    fn default() -> Self {
        Self {
            name: "gins solution".into(),
            altitude: KmlAltitude::default(),
            gps_utc_offset_s: GPS_UTC_OFFSET_S,
            points: true,
        }
    }
}

/// `text` with the five XML special characters replaced by their entities (valid in element content and
/// in attribute values alike) and carriage returns by `&#13;` (a parser turns a literal one into a line
/// feed). The characters XML 1.0 forbids (controls other than tab, line feed and carriage return; U+FFFE,
/// U+FFFF) are replaced by U+FFFD.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            // A parser normalises a literal carriage return to a line feed; a character reference survives.
            '\r' => s.push_str("&#13;"),
            '\t' | '\n' => s.push(c),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => s.push('\u{FFFD}'),
            c => s.push(c),
        }
    }
    s
}

/// The style id of a status.
pub fn style_id(status: FilterStatus) -> &'static str {
    match status {
        FilterStatus::Aligning => "aligning",
        FilterStatus::NineState => "nine-state",
        FilterStatus::Full => "full",
    }
}

/// KML colours are `aabbggrr`.
const STYLES: [(&str, &str); 3] = [("aligning", "ff0000ff"), ("nine-state", "ff00ffff"), ("full", "ff00ff00")];

fn coords(s: &mut String, row: &SolutionRow, alt: KmlAltitude) {
    let h = match alt {
        KmlAltitude::ClampToGround => row.position.height_m,
        KmlAltitude::Absolute { undulation_m } => row.position.height_m - undulation_m,
    };
    fixed(s, row.position.lon_rad.to_degrees(), 9, 0);
    s.push(',');
    fixed(s, row.position.lat_rad.to_degrees(), 9, 0);
    s.push(',');
    fixed(s, h, 4, 0);
}

fn sigma_text(v: f64, scale: f64, prec: usize) -> String {
    if v.is_finite() { format!("{:.prec$}", v * scale) } else { "n/a".into() }
}

/// Write the KML of `rows` to `out` (`file` names it in errors).
pub fn write_kml_to(out: &mut impl Write, file: &Path, rows: &[SolutionRow], opts: &KmlOptions) -> Result<(), Error> {
    if let KmlAltitude::Absolute { undulation_m } = opts.altitude {
        if !(undulation_m.is_finite() && undulation_m.abs() <= 200.0) {
            return Err(Error::Format {
                file: file.to_path_buf(),
                reason: format!("geoid undulation {undulation_m} m is not within +-200 m"),
            });
        }
    }
    for (k, r) in rows.iter().enumerate() {
        check_position(file, k, r)?;
    }
    let io = |source| Error::Io { path: file.to_path_buf(), source };
    let mode = match opts.altitude {
        KmlAltitude::ClampToGround => "clampToGround",
        KmlAltitude::Absolute { .. } => "absolute",
    };
    let mut s = String::with_capacity(1 << 16);
    s.push_str(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n",
    );
    let _ = writeln!(s, "<name>{}</name>", escape(&opts.name));
    for (id, colour) in STYLES {
        let _ = writeln!(
            s,
            "<Style id=\"{id}\"><IconStyle><color>{colour}</color><scale>0.5</scale><Icon><href>\
             http://maps.google.com/mapfiles/kml/shapes/shaded_dot.png</href></Icon></IconStyle>\
             <LabelStyle><scale>0</scale></LabelStyle></Style>"
        );
    }
    s.push_str("<Style id=\"track\"><LineStyle><color>ffffffff</color><width>2</width></LineStyle></Style>\n");
    if rows.len() >= 2 {
        let _ = writeln!(
            s,
            "<Placemark><name>track</name><styleUrl>#track</styleUrl><LineString><tessellate>1</tessellate>\
             <altitudeMode>{mode}</altitudeMode><coordinates>"
        );
        for r in rows {
            coords(&mut s, r, opts.altitude);
            s.push('\n');
            if s.len() > 1 << 16 {
                out.write_all(s.as_bytes()).map_err(io)?;
                s.clear();
            }
        }
        s.push_str("</coordinates></LineString></Placemark>\n");
    }
    if opts.points {
        s.push_str("<Folder><name>epochs</name>\n");
        for r in rows {
            let c = civil(r.time, opts.gps_utc_offset_s, 3);
            let _ = write!(
                s,
                "<Placemark><TimeStamp><when>{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z</when></TimeStamp>\
                 <styleUrl>#{}</styleUrl><description>GPST {} s, {}, sigma N/E/D {}/{}/{} m, heading {} deg \
                 (sigma {} deg)</description><Point><altitudeMode>{mode}</altitudeMode><coordinates>",
                c.year,
                c.month,
                c.day,
                c.hour,
                c.minute,
                c.second,
                c.frac,
                style_id(r.status),
                r.time,
                r.status,
                sigma_text(r.sigma_pos_ned_m.x, 1.0, 3),
                sigma_text(r.sigma_pos_ned_m.y, 1.0, 3),
                sigma_text(r.sigma_pos_ned_m.z, 1.0, 3),
                sigma_text(r.euler.heading_rad.to_degrees().rem_euclid(360.0), 1.0, 2),
                sigma_text(r.sigma_euler_rad.z, 1f64.to_degrees(), 2),
            );
            coords(&mut s, r, opts.altitude);
            s.push_str("</coordinates></Point></Placemark>\n");
            if s.len() > 1 << 16 {
                out.write_all(s.as_bytes()).map_err(io)?;
                s.clear();
            }
        }
        s.push_str("</Folder>\n");
    }
    s.push_str("</Document>\n</kml>\n");
    out.write_all(s.as_bytes()).map_err(io)?;
    out.flush().map_err(io)
}

/// Write the KML of `rows` to `path`, atomically (a failed write leaves the previous file).
pub fn write_kml(path: &Path, rows: &[SolutionRow], opts: &KmlOptions) -> Result<(), Error> {
    let mut f = AtomicFile::create(path)?;
    write_kml_to(&mut f, path, rows, opts)?;
    f.commit()
}

/// The KML of `rows`, in memory.
pub fn to_kml_string(rows: &[SolutionRow], opts: &KmlOptions) -> Result<String, Error> {
    let mut out = Vec::new();
    write_kml_to(&mut out, &PathBuf::from("<kml>"), rows, opts)?;
    Ok(String::from_utf8_lossy(&out).into_owned())
}
