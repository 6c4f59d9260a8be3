//! The fields of `/PartType0` and their units, as SWIFT describes them.
//!
//! Every dataset carries SWIFT's unit attributes (the exponents of U_M, U_L, U_t, U_I, U_T, the
//! conversion factor to cgs and its expression) plus `Unit (SI)`, so h5py, swiftsimio and our
//! own reader all know what the numbers mean. gi writes SI values, so its `/Units` group says
//! U_M = 1000 g, U_L = 100 cm, U_t = 1 s.

/// Powers of the base units of one quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dimension {
    pub mass: f32,
    pub length: f32,
    pub time: f32,
    pub temperature: f32,
}

const fn dim(mass: f32, length: f32, time: f32, temperature: f32) -> Dimension {
    Dimension {
        mass,
        length,
        time,
        temperature,
    }
}

/// The stored type of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// f64 values, `columns` per particle.
    Float { columns: usize },
    /// Unsigned 64-bit integers (particle IDs).
    U64,
    /// Signed 32-bit integers (material IDs).
    I32,
}

/// One dataset of `/PartType0`.
#[derive(Debug, Clone, Copy)]
pub struct FieldSpec {
    /// Dataset name, as SWIFT names it.
    pub name: &'static str,
    pub kind: Kind,
    pub dimension: Dimension,
    /// SWIFT's scale-factor exponent (irrelevant without cosmology, kept for swiftsimio).
    pub a_exponent: f32,
    /// Unit of the values gi stores.
    pub unit_si: &'static str,
    pub description: &'static str,
}

const LENGTH: Dimension = dim(0.0, 1.0, 0.0, 0.0);
const SPECIFIC_ENERGY: Dimension = dim(0.0, 2.0, -2.0, 0.0);
const NONE: Dimension = dim(0.0, 0.0, 0.0, 0.0);

pub const COORDINATES: FieldSpec = FieldSpec {
    name: "Coordinates",
    kind: Kind::Float { columns: 3 },
    dimension: LENGTH,
    a_exponent: 1.0,
    unit_si: "m",
    description: "Positions of the particles (gi: centred on the origin; SWIFT: box-centred)",
};
pub const VELOCITIES: FieldSpec = FieldSpec {
    name: "Velocities",
    kind: Kind::Float { columns: 3 },
    dimension: dim(0.0, 1.0, -1.0, 0.0),
    a_exponent: 0.0,
    unit_si: "m/s",
    description: "Velocities of the particles",
};
pub const MASSES: FieldSpec = FieldSpec {
    name: "Masses",
    kind: Kind::Float { columns: 1 },
    dimension: dim(1.0, 0.0, 0.0, 0.0),
    a_exponent: 0.0,
    unit_si: "kg",
    description: "Masses of the particles",
};
pub const INTERNAL_ENERGIES: FieldSpec = FieldSpec {
    name: "InternalEnergies",
    kind: Kind::Float { columns: 1 },
    dimension: SPECIFIC_ENERGY,
    a_exponent: -2.0,
    unit_si: "J/kg",
    description: "Thermal energies per unit mass of the particles",
};
pub const DENSITIES: FieldSpec = FieldSpec {
    name: "Densities",
    kind: Kind::Float { columns: 1 },
    dimension: dim(1.0, -3.0, 0.0, 0.0),
    a_exponent: -3.0,
    unit_si: "kg/m^3",
    description: "Densities of the particles",
};
pub const PRESSURES: FieldSpec = FieldSpec {
    name: "Pressures",
    kind: Kind::Float { columns: 1 },
    dimension: dim(1.0, -1.0, -2.0, 0.0),
    a_exponent: -5.0,
    unit_si: "Pa",
    description: "Pressures of the particles",
};
pub const SMOOTHING_LENGTHS: FieldSpec = FieldSpec {
    name: "SmoothingLengths",
    kind: Kind::Float { columns: 1 },
    dimension: LENGTH,
    a_exponent: 1.0,
    unit_si: "m",
    description: "Smoothing lengths; the kernel support radius is this times HydroScheme/Kernel gamma (gi writes support radii, Kernel gamma = 1)",
};
pub const PARTICLE_IDS: FieldSpec = FieldSpec {
    name: "ParticleIDs",
    kind: Kind::U64,
    dimension: NONE,
    a_exponent: 0.0,
    unit_si: "-",
    description:
        "Unique IDs of the particles; body k of a gi scene has IDs in [k*1e12, (k+1)*1e12)",
};
pub const MATERIAL_IDS: FieldSpec = FieldSpec {
    name: "MaterialIDs",
    kind: Kind::I32,
    dimension: NONE,
    a_exponent: 0.0,
    unit_si: "-",
    description: "Material IDs of the particles (see /Materials)",
};
pub const TEMPERATURES: FieldSpec = FieldSpec {
    name: "Temperatures",
    kind: Kind::Float { columns: 1 },
    dimension: dim(0.0, 0.0, 0.0, 1.0),
    a_exponent: 0.0,
    unit_si: "K",
    description: "Temperatures of the particles, (u - u_cold)/c_v",
};
pub const POTENTIALS: FieldSpec = FieldSpec {
    name: "Potentials",
    kind: Kind::Float { columns: 1 },
    dimension: SPECIFIC_ENERGY,
    a_exponent: 0.0,
    unit_si: "J/kg",
    description: "Gravitational potentials of the particles",
};
pub const ISENTROPE_LABELS: FieldSpec = FieldSpec {
    name: "IsentropeLabels",
    kind: Kind::Float { columns: 1 },
    dimension: SPECIFIC_ENERGY,
    a_exponent: 0.0,
    unit_si: "J/kg",
    description: "ISPH isentrope labels v: the specific energy of the particle's isentrope at the reference density",
};

/// The unit system of a file: the cgs value of its mass, length, time and temperature units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitSystem {
    pub mass_g: f64,
    pub length_cm: f64,
    pub time_s: f64,
    pub temperature_k: f64,
}

impl UnitSystem {
    /// SI expressed in cgs, the units gi writes.
    pub const SI: UnitSystem = UnitSystem {
        mass_g: 1000.0,
        length_cm: 100.0,
        time_s: 1.0,
        temperature_k: 1.0,
    };

    /// Factor from this unit system to cgs for a quantity of dimension `d`.
    pub fn to_cgs(&self, d: Dimension) -> f64 {
        self.mass_g.powf(d.mass as f64)
            * self.length_cm.powf(d.length as f64)
            * self.time_s.powf(d.time as f64)
            * self.temperature_k.powf(d.temperature as f64)
    }

    /// Factor from this unit system to SI for a quantity of dimension `d`. Written as ratios
    /// to the SI units so that an SI file gets exactly 1 (no rounding on a round trip).
    pub fn to_si(&self, d: Dimension) -> f64 {
        (self.mass_g / 1000.0).powf(d.mass as f64)
            * (self.length_cm / 100.0).powf(d.length as f64)
            * self.time_s.powf(d.time as f64)
            * self.temperature_k.powf(d.temperature as f64)
    }
}

/// SWIFT's "Expression for physical CGS units" string of a dimension.
pub fn cgs_expression(d: Dimension, a_exponent: f32) -> String {
    let mut parts = Vec::new();
    if a_exponent != 0.0 {
        parts.push(power("a", a_exponent));
    }
    for (sym, e) in [
        ("U_M", d.mass),
        ("U_L", d.length),
        ("U_t", d.time),
        ("U_T", d.temperature),
    ] {
        if e != 0.0 {
            parts.push(power(sym, e));
        }
    }
    let mut cgs = Vec::new();
    for (sym, e) in [
        ("g", d.mass),
        ("cm", d.length),
        ("s", d.time),
        ("K", d.temperature),
    ] {
        if e != 0.0 {
            cgs.push(power(sym, e));
        }
    }
    let cgs = if cgs.is_empty() {
        "-".to_string()
    } else {
        cgs.join(" ")
    };
    format!("{}  [ {} ]", parts.join(" "), cgs)
}

fn power(sym: &str, e: f32) -> String {
    if e == 1.0 {
        sym.to_string()
    } else {
        format!("{sym}^{e}")
    }
}

/// Particles of body k of a scene (0 the first, e.g. the target; 1 the impactor) carry IDs
/// in [k·BODY_ID_STRIDE, (k+1)·BODY_ID_STRIDE): the origin of every particle can be read
/// from its ID alone, by any reader.
pub const BODY_ID_STRIDE: u64 = 1_000_000_000_000;

/// The scene body (0, 1, ...) a particle ID belongs to, by [`BODY_ID_STRIDE`].
pub fn body_of_id(id: u64) -> u64 {
    id / BODY_ID_STRIDE
}
