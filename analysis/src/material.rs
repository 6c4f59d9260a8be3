//! The material table: Tillotson constants, their sources, stable material IDs, and the
//! region boundaries the phase diagrams draw.
//!
//! This lives in the lower crate because both the simulator (which evaluates the equation of
//! state) and the analysis (which classifies particles into Tillotson regions and stores the
//! table in every snapshot) need it; it is written once, here.
//!
//! Material IDs are stable and, where SWIFT has the same material, equal to SWIFT's planetary
//! IDs (`Til_iron` = 100, `Til_granite` = 101, `Til_water` = 102, `Til_basalt` = 103,
//! `Til_ice` = 104), so a snapshot written by gi means the same thing to SWIFT tools. Olivine has
//! no SWIFT counterpart and gets 110, a Tillotson-type ID SWIFT does not use. User-defined
//! materials choose their own ID; it must not collide with a built-in one.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

/// The ten Tillotson constants of one material (Tillotson 1962; the paper's Table A1), plus the
/// specific heat used for temperatures, all in SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tillotson {
    /// Material name, e.g. "granite" (lower case, used on the command line and in scenes).
    pub name: String,
    /// Stable material ID stored in snapshots (`MaterialIDs`).
    pub id: i32,
    /// Where the constants come from (publication).
    pub source: String,
    /// Reference density ρ0 (kg/m³).
    pub rho0_kg_m3: f64,
    /// Dimensionless Tillotson parameter a.
    pub a: f64,
    /// Dimensionless Tillotson parameter b.
    pub b: f64,
    /// Bulk modulus-like parameter A (Pa).
    pub a_pa: f64,
    /// Non-linear compression parameter B (Pa).
    pub b_pa: f64,
    /// Reference specific energy u0 (J/kg).
    pub u0_j_kg: f64,
    /// Specific energy of incipient vaporisation u_s (J/kg).
    pub us_j_kg: f64,
    /// Specific energy of complete vaporisation u_s' (J/kg).
    pub us2_j_kg: f64,
    /// Dimensionless expansion exponent α.
    pub alpha: f64,
    /// Dimensionless expansion exponent β.
    pub beta: f64,
    /// Specific heat at constant volume c_v (J/kg/K); not a Tillotson constant, from literature.
    pub cv_j_kg_k: f64,
}

/// The four Tillotson regions of the u–ρ plane (the paper's Appendix A and Fig. 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Region {
    /// Compressed states, ρ ≥ ρ0: cold form (eq. A1).
    I,
    /// Expanded cold states, ρ < ρ0 and u ≤ u_s: cold form (eq. A1).
    II,
    /// Expanded intermediate states, ρ < ρ0 and u_s < u < u_s': mixture (eq. A3).
    III,
    /// Expanded hot states, ρ < ρ0 and u ≥ u_s': vapour form (eq. A2).
    IV,
}

impl Region {
    /// All regions, in order.
    pub const ALL: [Region; 4] = [Region::I, Region::II, Region::III, Region::IV];

    /// The Roman numeral, as printed and stored.
    pub fn as_str(self) -> &'static str {
        match self {
            Region::I => "I",
            Region::II => "II",
            Region::III => "III",
            Region::IV => "IV",
        }
    }
}

impl fmt::Display for Region {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Tillotson {
    /// The region of the state (ρ in kg/m³, u in J/kg), from ρ0, u_s and u_s' alone.
    pub fn region(&self, rho_kg_m3: f64, u_j_kg: f64) -> Region {
        if rho_kg_m3 >= self.rho0_kg_m3 {
            Region::I
        } else if u_j_kg <= self.us_j_kg {
            Region::II
        } else if u_j_kg < self.us2_j_kg {
            Region::III
        } else {
            Region::IV
        }
    }

    /// Checks that every constant is finite and physically meaningful.
    pub fn validate(&self) -> Result<(), MaterialError> {
        let positive = [
            ("rho0_kg_m3", self.rho0_kg_m3),
            ("a_pa", self.a_pa),
            ("u0_j_kg", self.u0_j_kg),
            ("us_j_kg", self.us_j_kg),
            ("us2_j_kg", self.us2_j_kg),
            ("cv_j_kg_k", self.cv_j_kg_k),
        ];
        let non_negative = [
            ("a", self.a),
            ("b", self.b),
            ("b_pa", self.b_pa),
            ("alpha", self.alpha),
            ("beta", self.beta),
        ];
        let bad = |field: &str, why: &str| MaterialError::BadParameter {
            material: self.name.clone(),
            field: field.to_string(),
            why: why.to_string(),
        };
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(field, &format!("must be finite and > 0, got {v}")));
            }
        }
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(field, &format!("must be finite and >= 0, got {v}")));
            }
        }
        if self.us2_j_kg <= self.us_j_kg {
            return Err(bad(
                "us2_j_kg",
                &format!(
                    "complete vaporisation energy ({}) must exceed incipient ({})",
                    self.us2_j_kg, self.us_j_kg
                ),
            ));
        }
        if self.name.trim().is_empty() {
            return Err(bad("name", "must not be empty"));
        }
        Ok(())
    }
}

/// Errors from the material table.
#[derive(Debug, thiserror::Error)]
pub enum MaterialError {
    #[error("unknown material '{name}'; known materials: {known}")]
    Unknown { name: String, known: String },
    #[error("unknown material ID {id}; known IDs: {known}")]
    UnknownId { id: i32, known: String },
    #[error("material '{material}': parameter '{field}' {why}")]
    BadParameter {
        material: String,
        field: String,
        why: String,
    },
    #[error("material '{name}' (ID {id}) collides with the existing material '{existing}'")]
    Collision {
        name: String,
        id: i32,
        existing: String,
    },
    #[error("{path}: {message}")]
    File { path: String, message: String },
}

/// Densities and energies in cgs in the paper; these are the same numbers in SI.
fn builtin(
    name: &str,
    id: i32,
    source: &str,
    [rho0, a, b, a_pa, b_pa, u0, us, us2, alpha, beta, cv]: [f64; 11],
) -> Tillotson {
    Tillotson {
        name: name.to_string(),
        id,
        source: source.to_string(),
        rho0_kg_m3: rho0,
        a,
        b,
        a_pa,
        b_pa,
        u0_j_kg: u0,
        us_j_kg: us,
        us2_j_kg: us2,
        alpha,
        beta,
        cv_j_kg_k: cv,
    }
}

/// The six materials of the paper's Table A1, converted to SI.
///
/// c_v is not a Tillotson constant: granite and iron use the paper's values; basalt uses
/// SWIFT's 790 J/kg/K; ice 2090 J/kg/K (ice Ih near 273 K, Feistel & Wagner 2006); olivine
/// 843 J/kg/K (forsterite at 298 K, Robie & Hemingway 1995); water 4130 J/kg/K (isochoric,
/// liquid at 298 K, IAPWS-95).
pub fn builtin_materials() -> Vec<Tillotson> {
    vec![
        builtin(
            "granite",
            101,
            "Benz et al. (1986), via Reinhardt & Stadel (2017) Table A1; c_v from the paper",
            [
                2700.0, 0.5, 1.3, 1.8e10, 1.8e10, 1.6e7, 3.5e6, 1.8e7, 5.0, 5.0, 790.0,
            ],
        ),
        builtin(
            "basalt",
            103,
            "Benz & Asphaug (1999), via Reinhardt & Stadel (2017) Table A1; c_v 790 J/kg/K as SWIFT",
            [
                2700.0, 0.5, 1.5, 2.67e10, 2.67e10, 4.87e8, 4.72e6, 1.82e7, 5.0, 5.0, 790.0,
            ],
        ),
        builtin(
            "iron",
            100,
            "Benz et al. (1987), via Reinhardt & Stadel (2017) Table A1; c_v from the paper",
            [
                7860.0, 0.5, 1.5, 1.28e11, 1.05e11, 9.5e6, 1.42e6, 8.45e6, 5.0, 5.0, 449.0,
            ],
        ),
        builtin(
            "ice",
            104,
            "Benz & Asphaug (1999), via Reinhardt & Stadel (2017) Table A1; c_v of ice Ih (Feistel & Wagner 2006)",
            [
                917.0, 0.3, 0.1, 9.47e9, 9.47e9, 1.0e7, 7.73e5, 3.04e6, 10.0, 5.0, 2090.0,
            ],
        ),
        builtin(
            "olivine",
            110,
            "Marinova et al. (2011), via Reinhardt & Stadel (2017) Table A1; c_v of forsterite (Robie & Hemingway 1995)",
            [
                3500.0, 0.5, 1.4, 1.31e11, 4.9e10, 5.5e8, 4.5e6, 1.5e7, 5.0, 5.0, 843.0,
            ],
        ),
        builtin(
            "water",
            102,
            "Woolfson (2007), via Reinhardt & Stadel (2017) Table A1; c_v of liquid water (IAPWS-95)",
            [
                1000.0, 0.5, 0.9, 2.0e10, 1.0e10, 2.0e6, 4.0e5, 2.0e6, 5.0, 5.0, 4130.0,
            ],
        ),
    ]
}

/// SWIFT planetary material IDs for Tillotson materials, mapped to gi's material names.
/// SWIFT's `Til_*` constants differ slightly from Table A1 (e.g. granite ρ0 = 2680 kg/m³):
/// a SWIFT snapshot read by gi is interpreted with gi's constants for the same material.
pub const SWIFT_TILLOTSON_IDS: [(i32, &str); 5] = [
    (100, "iron"),
    (101, "granite"),
    (102, "water"),
    (103, "basalt"),
    (104, "ice"),
];

/// A set of materials addressable by name and by ID.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MaterialTable {
    materials: Vec<Tillotson>,
}

/// The layout of a user material file: `[[material]]` tables with the fields of [`Tillotson`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialFile {
    material: Vec<Tillotson>,
}

impl Default for MaterialTable {
    fn default() -> Self {
        Self::builtin()
    }
}

impl MaterialTable {
    /// The built-in materials of Table A1.
    pub fn builtin() -> Self {
        MaterialTable {
            materials: builtin_materials(),
        }
    }

    /// A table from explicit materials (e.g. read back from a snapshot), checked for collisions.
    pub fn from_materials(materials: Vec<Tillotson>) -> Result<Self, MaterialError> {
        let mut table = MaterialTable {
            materials: Vec::new(),
        };
        for m in materials {
            table.add(m)?;
        }
        Ok(table)
    }

    /// Adds a material after validating it; names and IDs must be new.
    pub fn add(&mut self, material: Tillotson) -> Result<(), MaterialError> {
        material.validate()?;
        if let Some(existing) = self
            .materials
            .iter()
            .find(|m| m.id == material.id || m.name == material.name)
        {
            return Err(MaterialError::Collision {
                name: material.name,
                id: material.id,
                existing: existing.name.clone(),
            });
        }
        self.materials.push(material);
        Ok(())
    }

    /// Adds the user-defined materials of a TOML file (`[[material]]` tables with every field
    /// of [`Tillotson`]); a missing or unknown field is an error naming the file.
    pub fn load_toml_file(&mut self, path: &Path) -> Result<(), MaterialError> {
        let text = std::fs::read_to_string(path).map_err(|e| MaterialError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        self.load_toml_str(&text).map_err(|e| MaterialError::File {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// As [`Self::load_toml_file`], from a string.
    pub fn load_toml_str(&mut self, text: &str) -> Result<(), MaterialError> {
        let file: MaterialFile = toml::from_str(text).map_err(|e| MaterialError::File {
            path: "<toml>".to_string(),
            message: e.to_string(),
        })?;
        for m in file.material {
            self.add(m)?;
        }
        Ok(())
    }

    /// All materials, in insertion order.
    pub fn materials(&self) -> &[Tillotson] {
        &self.materials
    }

    /// The material called `name` (case-insensitive), or an error listing the known names.
    pub fn by_name(&self, name: &str) -> Result<&Tillotson, MaterialError> {
        self.materials
            .iter()
            .find(|m| m.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| MaterialError::Unknown {
                name: name.to_string(),
                known: self.names().join(", "),
            })
    }

    /// The material with ID `id`, or an error listing the known IDs.
    pub fn by_id(&self, id: i32) -> Result<&Tillotson, MaterialError> {
        self.materials
            .iter()
            .find(|m| m.id == id)
            .ok_or_else(|| MaterialError::UnknownId {
                id,
                known: self
                    .materials
                    .iter()
                    .map(|m| format!("{} ({})", m.id, m.name))
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    /// Material names, in order.
    pub fn names(&self) -> Vec<String> {
        self.materials.iter().map(|m| m.name.clone()).collect()
    }

    /// The gi material ID for a SWIFT planetary material ID, if gi has that material.
    pub fn id_from_swift(&self, swift_id: i32) -> Option<i32> {
        let name = SWIFT_TILLOTSON_IDS
            .iter()
            .find(|(id, _)| *id == swift_id)?
            .1;
        self.by_name(name).ok().map(|m| m.id)
    }

    /// The subset of this table whose IDs appear in `ids` (for storing in a snapshot).
    pub fn subset(&self, ids: &[i32]) -> MaterialTable {
        let wanted: BTreeMap<i32, ()> = ids.iter().map(|&i| (i, ())).collect();
        MaterialTable {
            materials: self
                .materials
                .iter()
                .filter(|m| wanted.contains_key(&m.id))
                .cloned()
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_table_is_valid_and_unique() {
        let t = MaterialTable::from_materials(builtin_materials()).expect("valid builtins");
        assert_eq!(t.materials().len(), 6);
        for m in t.materials() {
            assert!(!m.source.is_empty(), "{} has no source", m.name);
        }
    }

    #[test]
    fn unknown_material_lists_known_names() {
        let err = MaterialTable::builtin().by_name("cheese").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("cheese") && msg.contains("granite") && msg.contains("olivine"));
    }

    #[test]
    fn user_material_from_toml() {
        let mut t = MaterialTable::builtin();
        t.load_toml_str(
            r#"
            [[material]]
            name = "dunite"
            id = 900
            source = "test"
            rho0_kg_m3 = 3320.0
            a = 0.5
            b = 1.5
            a_pa = 1.3e11
            b_pa = 5e10
            u0_j_kg = 4.87e8
            us_j_kg = 4.72e6
            us2_j_kg = 1.82e7
            alpha = 5.0
            beta = 5.0
            cv_j_kg_k = 1000.0
            "#,
        )
        .unwrap();
        assert_eq!(t.by_name("dunite").unwrap().id, 900);
        assert_eq!(t.by_id(900).unwrap().rho0_kg_m3, 3320.0);
    }

    #[test]
    fn user_material_missing_field_is_named() {
        let mut t = MaterialTable::builtin();
        let err = t
            .load_toml_str("[[material]]\nname = \"x\"\nid = 901\nsource = \"s\"\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("missing field"), "{err}");
    }

    #[test]
    fn colliding_id_is_rejected() {
        let mut t = MaterialTable::builtin();
        let mut m = t.by_name("granite").unwrap().clone();
        m.name = "granite2".into();
        assert!(matches!(t.add(m), Err(MaterialError::Collision { .. })));
    }

    #[test]
    fn regions_follow_thresholds() {
        let g = MaterialTable::builtin().by_name("granite").unwrap().clone();
        assert_eq!(g.region(3000.0, 1e9), Region::I);
        assert_eq!(g.region(2000.0, 1e6), Region::II);
        assert_eq!(g.region(2000.0, 1e7), Region::III);
        assert_eq!(g.region(2000.0, 2e7), Region::IV);
    }

    #[test]
    fn swift_ids_map_to_same_named_material() {
        let t = MaterialTable::builtin();
        for (swift, name) in SWIFT_TILLOTSON_IDS {
            assert_eq!(t.id_from_swift(swift), Some(t.by_name(name).unwrap().id));
        }
    }
}
