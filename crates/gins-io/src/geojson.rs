//! GeoJSON (RFC 7946) writers: the solution track as a `LineString`, and any set of points with properties
//! (the outage sweep's end errors, for one) as `Point` features, for QGIS, geojson.io, Leaflet, kepler.gl.
//!
//! ## Mapping
//! - Positions are `[lon, lat, h]`: degrees WGS84 rounded to 9 decimals (0.1 mm), and the **ellipsoidal**
//!   height in metres rounded to 0.1 mm, which is what RFC 7946 (section 4) defines the third coordinate to be.
//! - [`track`]: a `FeatureCollection` with one `Feature` whose geometry is the `LineString` of every row
//!   (`null` geometry for fewer than two rows: RFC 7946 requires two positions), with properties
//!   `epochs`, `start_gps_week`, `start_gps_sow_s`, `end_gps_week`, `end_gps_sow_s` (`null` when empty) and
//!   `epochs_aligning`, `epochs_9_state`, `epochs_full`.
//! - [`points`]: a `FeatureCollection` with one `Point` `Feature` per [`PointFeature`], its properties as
//!   given. [`number`] turns a value into a JSON number, or `null` where there is none (NaN, infinite:
//!   JSON has no NaN, and `serde_json` would otherwise write `null` without saying so).
//!
//! Written through `serde_json` (the format's escaping, number syntax and UTF-8 are then right by
//! construction) and re-exported here as [`Map`] and [`Value`], so properties need no direct dependency.
//!
//! ## The outage sweep
//! gins-eval depends on gins-io, so the sweep's `OutageResult` stays out of this crate; the sweep builds a
//! [`PointFeature`] per outage at the navigator's position at the outage end, with the result's fields as
//! properties, and calls [`write_points`]:
//!
//! ```
//! use gins_io::geojson::{self, Map, PointFeature, Value};
//! use ins_core::Geodetic;
//! // What the sweep has for one outage (start in seconds of week, errors north/east/up in metres).
//! let (start_sow_s, end_error_neu_m, sigma_neu_m) = (152_300.0, [0.41, -0.22, 0.13], [0.35, 0.30, f64::NAN]);
//! let mut properties = Map::new();
//! properties.insert("start_sow_s".into(), geojson::number(start_sow_s));
//! for (k, axis) in ["n", "e", "u"].iter().enumerate() {
//!     properties.insert(format!("end_error_{axis}_m"), geojson::number(end_error_neu_m[k]));
//!     properties.insert(format!("sigma_{axis}_m"), geojson::number(sigma_neu_m[k]));
//! }
//! properties.insert("horizontal_m".into(), geojson::number(end_error_neu_m[0].hypot(end_error_neu_m[1])));
//! let p = PointFeature { position: Geodetic::from_degrees(44.2325, -76.4665, 39.9), properties };
//! let json = geojson::points(&[p]);
//! assert_eq!(json["features"][0]["properties"]["sigma_u_m"], Value::Null);
//! assert_eq!(json["features"][0]["geometry"]["coordinates"][0], -76.4665);
//! ```

use std::io::Write;
use std::path::Path;

use ins_core::{Geodetic, GpsTime};
use serde_json::json;
pub use serde_json::{Map, Value};

use crate::rtklib_pos::check_position;
use crate::{AtomicFile, Error, FilterStatus, SolutionRow};

/// A point with properties, for [`points`].
#[derive(Clone, Debug, PartialEq)]
pub struct PointFeature {
    /// Where (ellipsoidal height).
    pub position: Geodetic,
    /// The feature's properties.
    pub properties: Map<String, Value>,
}

/// `v` as a JSON number, `null` if it is not finite.
pub fn number(v: f64) -> Value {
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

fn round(v: f64, scale: f64) -> f64 {
    (v * scale).round() / scale
}

/// `[lon, lat, h]`, degrees to 1e-9 and metres to 1e-4; `null` entries where not finite.
pub fn position(p: &Geodetic) -> Value {
    Value::Array(vec![
        number(round(p.lon_rad.to_degrees(), 1e9)),
        number(round(p.lat_rad.to_degrees(), 1e9)),
        number(round(p.height_m, 1e4)),
    ])
}

fn week_sow(t: Option<GpsTime>) -> (Value, Value) {
    match t {
        Some(t) => (json!(t.week()), number(t.sow_s())),
        None => (Value::Null, Value::Null),
    }
}

/// The track of `rows` as a `FeatureCollection` (see the module doc). Rows with a non-finite position are
/// written with `null` coordinates; [`write_track`] refuses them.
pub fn track(rows: &[SolutionRow]) -> Value {
    let geometry = if rows.len() >= 2 {
        json!({
            "type": "LineString",
            "coordinates": rows.iter().map(|r| position(&r.position)).collect::<Vec<_>>(),
        })
    } else {
        Value::Null
    };
    let count = |s: FilterStatus| rows.iter().filter(|r| r.status == s).count();
    let (sw, ss) = week_sow(rows.first().map(|r| r.time));
    let (ew, es) = week_sow(rows.last().map(|r| r.time));
    json!({
        "type": "FeatureCollection",
        "features": [{
            "type": "Feature",
            "geometry": geometry,
            "properties": {
                "epochs": rows.len(),
                "start_gps_week": sw,
                "start_gps_sow_s": ss,
                "end_gps_week": ew,
                "end_gps_sow_s": es,
                "epochs_aligning": count(FilterStatus::Aligning),
                "epochs_9_state": count(FilterStatus::NineState),
                "epochs_full": count(FilterStatus::Full),
            },
        }],
    })
}

/// The points as a `FeatureCollection` of `Point` features.
pub fn points(points: &[PointFeature]) -> Value {
    let features: Vec<Value> = points
        .iter()
        .map(|p| {
            json!({
                "type": "Feature",
                "geometry": { "type": "Point", "coordinates": position(&p.position) },
                "properties": Value::Object(p.properties.clone()),
            })
        })
        .collect();
    json!({ "type": "FeatureCollection", "features": features })
}

fn write_value(path: &Path, value: &Value) -> Result<(), Error> {
    let mut f = AtomicFile::create(path)?;
    let io = |source| Error::Io { path: path.to_path_buf(), source };
    serde_json::to_writer(&mut f, value).map_err(|e| io(e.into()))?;
    f.write_all(b"\n").map_err(io)?;
    f.commit()
}

/// Write the track of `rows` to `path` ([`track`]), atomically. A row with a non-finite position is an
/// error naming it.
pub fn write_track(path: &Path, rows: &[SolutionRow]) -> Result<(), Error> {
    for (k, r) in rows.iter().enumerate() {
        check_position(path, k, r)?;
    }
    write_value(path, &track(rows))
}

/// Write the points to `path` ([`points`]), atomically. A point with a non-finite position is an error
/// naming it.
pub fn write_points(path: &Path, features: &[PointFeature]) -> Result<(), Error> {
    for (k, p) in features.iter().enumerate() {
        let q = &p.position;
        if ![q.lat_rad, q.lon_rad, q.height_m].iter().all(|v| v.is_finite()) {
            return Err(Error::Format {
                file: path.to_path_buf(),
                reason: format!("point {k}: position ({}, {}, {}) is not finite", q.lat_rad, q.lon_rad, q.height_m),
            });
        }
    }
    write_value(path, &points(features))
}
