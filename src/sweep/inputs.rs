//! The first-class scenario inputs (MODEL.md section 7) and how each propagates into the model:
//! mass scales I_yy (same radius of gyration) and the static loads; CG height moves e1, e2 and
//! the occupant points; belt stiffness keeps the 2 : 3 split and recomputes damping.

use crate::config::{Config, LoadedConfig};
use crate::error::InputError;
use crate::model::Params;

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
/// `vehicle` and `restraints` sections (`run::resolve_chunk` restores exactly those).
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
