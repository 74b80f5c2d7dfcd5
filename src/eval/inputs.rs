//! The first-class scenario inputs (MODEL.md section 7) and how each propagates into the model:
//! mass scales I_yy (same radius of gyration) and the static loads; CG height moves e1, e2 and
//! the occupant points; belt stiffness keeps the 2 : 3 split and recomputes damping. Every other
//! input of the crash model names a scalar of the base model config by its dotted key.

use crate::config::{Config, LoadedConfig};
use crate::error::InputError;
use crate::model::Params;

/// Inputs with their own propagation rules (MODEL.md section 7); every other input names a
/// scalar of the base model config by its dotted key.
pub const FIRST_CLASS: [&str; 5] = [
    "case",
    "impact_speed_kmh",
    "mass_kg",
    "cg_height_m",
    "belt_total_stiffness_npm",
];

/// The model config key a first-class input sets (its valid range is that key's).
pub fn first_class_key(name: &str) -> Option<&'static str> {
    match name {
        "impact_speed_kmh" => Some("scenario.impact_speed_kmh"),
        "mass_kg" => Some("vehicle.mass_kg"),
        "cg_height_m" => Some("vehicle.cg_height_m"),
        "belt_total_stiffness_npm" => Some("restraints.belt_total_stiffness_npm"),
        _ => None,
    }
}

/// The valid range of an input: its config key's (a first-class input's is the key it sets).
pub fn input_range(name: &str) -> Option<&'static crate::config::ranges::KeyRange> {
    crate::config::ranges::range_of(first_class_key(name).unwrap_or(name))
}

/// One scenario's varied inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScenarioInputs {
    pub case: u32,
    pub impact_speed_kmh: f64,
    pub mass_kg: f64,
    pub cg_height_m: f64,
    pub belt_total_stiffness_npm: f64,
}

impl ScenarioInputs {
    /// The config's nominal values for a case.
    pub fn nominal(cfg: &LoadedConfig, case: u32) -> Self {
        let c = &cfg.config;
        Self {
            case,
            impact_speed_kmh: c.scenario.impact_speed_kmh,
            mass_kg: c.vehicle.mass_kg,
            cg_height_m: c.vehicle.cg_height_m,
            belt_total_stiffness_npm: c.restraints.belt_total_stiffness_npm,
        }
    }

    /// Resolve into the flat parameters: the changes go through the config, so every derived
    /// value (e1, e2, static loads, occupant points, damping) follows as documented.
    pub fn resolve(&self, cfg: &LoadedConfig) -> Result<Params, InputError> {
        let mut c = cfg.clone();
        for (name, v) in [
            ("impact_speed_kmh", self.impact_speed_kmh),
            ("mass_kg", self.mass_kg),
            ("cg_height_m", self.cg_height_m),
            ("belt_total_stiffness_npm", self.belt_total_stiffness_npm),
        ] {
            apply_first_class(&mut c.config, name, v);
        }
        crate::config::validate(&c.source, &c.config)?;
        c.resolve(self.case)
    }
}

/// Apply a first-class input with its propagation rule. It changes only the `scenario`,
/// `vehicle` and `restraints` sections (`CrashModel::resolve_rows` restores exactly those).
pub fn apply_first_class(c: &mut Config, name: &str, v: f64) {
    match name {
        "impact_speed_kmh" => c.scenario.impact_speed_kmh = v,
        "mass_kg" => {
            // Same radius of gyration: I_yy scales with m; static loads follow at resolution.
            c.vehicle.iyy_kgm2 = crate::model::derive::pitch_inertia_for_mass(
                c.vehicle.iyy_kgm2,
                c.vehicle.mass_kg,
                v,
            );
            c.vehicle.mass_kg = v;
        }
        // e1, e2 and the occupant points follow the CG at resolution.
        "cg_height_m" => c.vehicle.cg_height_m = v,
        // The 2 : 3 split and the damping from zeta follow at resolution.
        "belt_total_stiffness_npm" => c.restraints.belt_total_stiffness_npm = v,
        _ => {}
    }
}

/// Refuse an input `name` of the crash model that is neither first-class nor a numeric key of
/// the base config (`base_source`, read as `base_table`; without it only first-class inputs
/// are known), naming `source` and `inputs.NAME`.
pub fn check_input_name(
    source: &str,
    base_source: &str,
    base_table: Option<&toml::Table>,
    name: &str,
) -> Result<(), InputError> {
    if FIRST_CLASS.contains(&name) || base_table.is_some_and(|t| is_scalar_key(t, name)) {
        return Ok(());
    }
    Err(InputError::new(
        source,
        format!("inputs.{name}"),
        format!(
            "unknown parameter: not a first-class input ({}) nor a numeric key of {base_source}",
            FIRST_CLASS.join(", ")
        ),
    ))
}

/// `key` names a number (float or integer) in the TOML table `t`.
pub fn is_scalar_key(t: &toml::Table, key: &str) -> bool {
    let mut node = t;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, p) in parts.iter().enumerate() {
        match node.get(*p) {
            Some(toml::Value::Table(sub)) if i + 1 < parts.len() => node = sub,
            Some(toml::Value::Float(_)) | Some(toml::Value::Integer(_)) if i + 1 == parts.len() => {
                return true
            }
            _ => return false,
        }
    }
    false
}
