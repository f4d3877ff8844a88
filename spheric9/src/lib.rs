//! The SPHERIC Test 9 benchmark as data: the tank, the fill, gravity, the rig's
//! parameters, the liquids (density, viscosity and its uncertainty) and the measured
//! maxima the record does not hold.
//!
//! The figures are written once, in `cases/data/spheric9.json`, which this crate embeds
//! (so that library users and FMUs need no file at run time); every default and preset
//! of the workspace reads them from [`data`]: `Tank::default()`, the SPH, shallow-water
//! and linear-sloshing defaults of `slosh-fluid`, `RollParams::default()` of
//! `slosh-structure`, and the case file's defaults and liquid presets of `slosh`.
//!
//! ```
//! let b = slosh_spheric9::data();
//! assert_eq!(b.fill, 0.092);
//! let water = b.liquid("water").unwrap();
//! assert_eq!(water.kinematic_viscosity(), 8.94e-4 / 998.0);
//! assert!(b.liquid("mercury").unwrap_err().to_string().contains("mercury"));
//! ```

use std::collections::BTreeMap;
use std::sync::OnceLock;

use serde::Deserialize;

/// The benchmark's data file as shipped (`cases/data/spheric9.json`), embedded.
pub const JSON: &str = include_str!("../../cases/data/spheric9.json");

/// The benchmark's data file, relative to the `cases/` folder.
pub const FILE: &str = "data/spheric9.json";

/// What can be wrong with the benchmark's data.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A liquid the data does not hold.
    #[error("the benchmark data has no liquid `{name}` (known: {known})")]
    UnknownLiquid {
        /// The name asked for.
        name: String,
        /// The names it holds, in the file's order, comma-separated.
        known: String,
    },
    /// A text that is not the data file's JSON.
    #[error("the benchmark data is malformed: {0}")]
    Malformed(#[source] serde_json::Error),
}

/// The tank (SPEC): a closed rectangle rolling about an axis O above its bottom.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankData {
    /// Inner length [m].
    pub length: f64,
    /// Inner height [m].
    pub height: f64,
    /// Height of the roll axis O above the inner bottom [m].
    pub axis_height: f64,
    /// Inner out-of-plane depth [m].
    pub depth: f64,
}

impl TankData {
    /// The inner bottom's height relative to O [m] (negative: below O).
    pub fn bottom(&self) -> f64 {
        -self.axis_height
    }
}

/// The rig's mechanical parameters (SPEC table), named as the case file names them.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigData {
    /// Moment of inertia of the rigid system about O, empty tank included [kg m^2].
    #[serde(rename = "I0")]
    pub i0: f64,
    /// The moving mass [kg].
    pub m: f64,
    /// Static moment of the rigid system about O [kg m] (negative: centre of gravity below O).
    #[serde(rename = "S_G")]
    pub s_g: f64,
    /// Dry (Coulomb) friction moment [N m].
    #[serde(rename = "K_df")]
    pub k_df: f64,
    /// Linear damping [N m s / rad].
    #[serde(rename = "B_phi")]
    pub b_phi: f64,
}

/// One liquid of the benchmark.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LiquidData {
    /// Density [kg/m^3].
    pub density: f64,
    /// Dynamic viscosity [Pa s].
    pub dynamic_viscosity: f64,
    /// The viscosity's relative standard uncertainty.
    pub viscosity_u_rel: f64,
    /// The measured max |phi| by window (`0-20`, `0-30`) [deg], where the record holds
    /// no history to take it from.
    #[serde(default)]
    pub measured_max_deg: Option<BTreeMap<String, f64>>,
}

impl LiquidData {
    /// The kinematic viscosity, dynamic viscosity over density [m^2/s].
    pub fn kinematic_viscosity(&self) -> f64 {
        self.dynamic_viscosity / self.density
    }
}

/// The benchmark's data ([`data`]: the embedded file).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spheric9 {
    /// Where the figures come from.
    #[serde(rename = "_source")]
    pub source: String,
    /// The tank.
    pub tank: TankData,
    /// The fill depth [m].
    pub fill: f64,
    /// Gravity [m/s^2].
    pub gravity: f64,
    /// The rig's parameters.
    pub rig: RigData,
    /// The liquids by name, in the file's order.
    #[serde(deserialize_with = "in_order")]
    pub liquids: Vec<(String, LiquidData)>,
}

/// A JSON object as its entries in the order written (serde_json's map would sort them).
fn in_order<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<(String, LiquidData)>, D::Error> {
    struct Visit;
    impl<'de> serde::de::Visitor<'de> for Visit {
        type Value = Vec<(String, LiquidData)>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an object of liquids by name")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
            let mut v: Vec<(String, LiquidData)> = Vec::new();
            while let Some((k, l)) = map.next_entry::<String, LiquidData>()? {
                if v.iter().any(|(n, _)| *n == k) {
                    return Err(serde::de::Error::custom(format!("liquid `{k}` given twice")));
                }
                v.push((k, l));
            }
            Ok(v)
        }
    }
    d.deserialize_map(Visit)
}

impl Spheric9 {
    /// Reads the data from the text of a data file.
    pub fn parse(text: &str) -> Result<Self, DataError> {
        serde_json::from_str(text).map_err(DataError::Malformed)
    }

    /// The liquids' names, in the file's order.
    pub fn liquid_names(&self) -> impl Iterator<Item = &str> {
        self.liquids.iter().map(|(n, _)| n.as_str())
    }

    /// A liquid's data; an unknown liquid is an error naming it and the known ones.
    pub fn liquid(&self, name: &str) -> Result<&LiquidData, DataError> {
        self.liquids.iter().find(|(n, _)| n == name).map(|(_, l)| l).ok_or_else(|| DataError::UnknownLiquid {
            name: name.to_string(),
            known: self.liquid_names().collect::<Vec<_>>().join(", "),
        })
    }

    /// Water, the liquid of the library's defaults.
    pub fn water(&self) -> &LiquidData {
        self.liquid("water").expect("the benchmark data holds water")
    }

    /// A liquid's measured maxima over 0-20 and 0-30 s [deg], if the data has them.
    pub fn measured_max(&self, name: &str) -> Option<[f64; 2]> {
        let m = self.liquid(name).ok()?.measured_max_deg.as_ref()?;
        Some([*m.get("0-20")?, *m.get("0-30")?])
    }
}

/// Checks that serde_json reads every number of the JSON text `json` to the same bits as
/// Rust's (correctly rounded) `str::parse::<f64>` does: its default float parser is
/// faster and may be one unit in the last place off, and a data file that replaces a
/// literal of the code must give the code's figures to the bit. Returns the first
/// number read otherwise.
pub fn numbers_read_exactly(json: &str) -> Result<(), String> {
    let (mut in_string, mut escaped, mut token) = (false, false, String::new());
    for c in json.chars().chain(std::iter::once(' ')) {
        if in_string {
            (escaped, in_string) = (!escaped && c == '\\', escaped || c != '"');
            continue;
        }
        let starts = c.is_ascii_digit() || c == '-';
        if starts || (!token.is_empty() && "+.eE".contains(c)) {
            token.push(c);
            continue;
        }
        if !token.is_empty() {
            let exact: f64 = token.parse().map_err(|e| format!("`{token}`: {e}"))?;
            let read: f64 = serde_json::from_str(&token).map_err(|e| format!("`{token}`: {e}"))?;
            if exact.to_bits() != read.to_bits() {
                return Err(format!("`{token}` reads as {read:e}, not {exact:e}"));
            }
            token.clear();
        }
        in_string = c == '"';
    }
    Ok(())
}

/// The benchmark's data, read once from the embedded file. (The file is checked by this
/// crate's tests; a malformed one is a build mistake, so this panics on it.)
pub fn data() -> &'static Spheric9 {
    static DATA: OnceLock<Spheric9> = OnceLock::new();
    DATA.get_or_init(|| Spheric9::parse(JSON).unwrap_or_else(|e| panic!("cases/data/spheric9.json: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_file_reads_with_water_first() {
        let b = data();
        assert_eq!(b.liquid_names().collect::<Vec<_>>(), ["water", "oil", "glycerin"]);
        assert_eq!(b.tank.bottom(), -0.47);
        assert!(b.water().measured_max_deg.is_none());
        assert_eq!(b.measured_max("oil").map(|m| m.len()), Some(2));
    }

    #[test]
    fn every_number_reads_as_the_code_would_write_it() {
        numbers_read_exactly(JSON).unwrap();
        assert!(numbers_read_exactly(r#"{"a": "x\" 1", "b": [1e-3, -0.5, true]}"#).is_ok());
    }

    #[test]
    fn an_unknown_liquid_is_named() {
        let e = data().liquid("mercury").unwrap_err().to_string();
        assert!(e.contains("`mercury`") && e.contains("water, oil, glycerin"), "{e}");
    }

    #[test]
    fn a_liquid_twice_or_an_unknown_field_is_refused() {
        let twice = JSON.replacen("\"oil\":", "\"water\":", 1);
        assert!(Spheric9::parse(&twice).unwrap_err().to_string().contains("given twice"));
        let extra = JSON.replacen("\"fill\":", "\"fil\": 1, \"fill\":", 1);
        assert!(Spheric9::parse(&extra).is_err());
    }
}
