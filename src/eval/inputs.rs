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

/// The valid range of an input: its config key's (a first-class input's is the key it sets,
/// a list element's is its list's). A list named whole is a scale factor on every element
/// (`KeyPath::Factor`): no declared range of its own.
pub fn input_range(name: &str) -> Option<&'static crate::config::ranges::KeyRange> {
    use crate::config::ranges::{range_of, Get};
    if let Some((list, _)) = element_of(name) {
        return range_of(list).filter(|r| matches!(r.get, Get::Each(_)));
    }
    range_of(first_class_key(name).unwrap_or(name)).filter(|r| matches!(r.get, Get::One(_)))
}

/// How an input that is a dotted key sets the base config's table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyPath<'a> {
    /// A number: set to the value.
    Scalar(&'a str),
    /// `key[i]`: element i of a list of numbers (a rail's `force_kn[2]`), set to the value.
    Element(&'a str, usize),
    /// A list of numbers named whole: every element multiplied by the value.
    Factor(&'a str),
}

impl<'a> KeyPath<'a> {
    /// The dotted key of the table value it changes (the list, for an element).
    pub fn key(&self) -> &'a str {
        match self {
            KeyPath::Scalar(k) | KeyPath::Element(k, _) | KeyPath::Factor(k) => k,
        }
    }
}

/// `list[i]` split into the list's key and the index.
fn element_of(name: &str) -> Option<(&str, usize)> {
    let inner = name.strip_suffix(']')?;
    let (list, index) = inner.rsplit_once('[')?;
    // Plain digits only, no leading zero: `force_kn[02]` or `[+2]` would be a second name of
    // element 2.
    let plain =
        index.chars().all(|c| c.is_ascii_digit()) && (index == "0" || !index.starts_with('0'));
    if !plain {
        return None;
    }
    let index = index.parse().ok()?;
    Some((list, index))
}

/// The value at the dotted `key` of `t` (through its tables).
fn value_at<'t>(t: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    let mut parts = key.split('.');
    let leaf = parts.next_back()?;
    let mut node = t;
    for p in parts {
        node = node.get(p)?.as_table()?;
    }
    node.get(leaf)
}

/// A TOML number (float or integer) as f64.
pub fn number(v: &toml::Value) -> Option<f64> {
    v.as_float().or(v.as_integer().map(|i| i as f64))
}

/// What `name` is in the table `t`: a number, an element of a list of numbers within its
/// length, or a list of numbers named whole; `None` for anything else.
pub fn key_path<'a>(t: &toml::Table, name: &'a str) -> Option<KeyPath<'a>> {
    let (key, index) = match element_of(name) {
        Some((list, i)) => (list, Some(i)),
        None => (name, None),
    };
    match (value_at(t, key)?, index) {
        (v, None) if number(v).is_some() => Some(KeyPath::Scalar(key)),
        (toml::Value::Array(a), _) if !a.is_empty() && a.iter().all(|x| number(x).is_some()) => {
            match index {
                Some(i) if i < a.len() => Some(KeyPath::Element(key, i)),
                Some(_) => None,
                None => Some(KeyPath::Factor(key)),
            }
        }
        _ => None,
    }
}

/// The value `name` (a `key_path` of `t`) has in `t`: the number, the element, or 1 for a
/// list's factor (the list as given).
pub fn base_value(t: &toml::Table, name: &str) -> Option<f64> {
    match key_path(t, name)? {
        KeyPath::Scalar(k) => number(value_at(t, k)?),
        KeyPath::Element(k, i) => number(value_at(t, k)?.as_array()?.get(i)?),
        KeyPath::Factor(_) => Some(1.0),
    }
}

/// The numbers of the list at `key` of `t`.
pub fn list_values(t: &toml::Table, key: &str) -> Option<Vec<f64>> {
    value_at(t, key)?.as_array()?.iter().map(number).collect()
}

/// Set the input `name` (a `key_path` of `t`, checked before) to `v` in `t`.
pub fn set_key(t: &mut toml::Table, name: &str, v: f64) {
    let path = key_path(t, name).expect("input names checked against the table at load");
    let parts: Vec<&str> = path.key().split('.').collect();
    let mut node = t;
    for p in &parts[..parts.len() - 1] {
        node = node
            .get_mut(*p)
            .and_then(|x| x.as_table_mut())
            .expect("key checked at load");
    }
    let leaf = parts[parts.len() - 1];
    match path {
        KeyPath::Scalar(_) => {
            node.insert(leaf.to_string(), toml::Value::Float(v));
        }
        KeyPath::Element(_, i) => {
            let list = node.get_mut(leaf).and_then(|x| x.as_array_mut());
            list.expect("a list")[i] = toml::Value::Float(v);
        }
        KeyPath::Factor(_) => {
            for x in node
                .get_mut(leaf)
                .and_then(|x| x.as_array_mut())
                .expect("a list")
            {
                *x = toml::Value::Float(number(x).expect("numbers") * v);
            }
        }
    }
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
    if FIRST_CLASS.contains(&name) || base_table.is_some_and(|t| is_input_key(t, name)) {
        return Ok(());
    }
    Err(InputError::new(
        source,
        format!("inputs.{name}"),
        format!(
            "unknown parameter: not a first-class input ({}) nor a numeric key of {base_source} \
                 (a number, a list of numbers as one scale factor, or one element `key[i]`)",
            FIRST_CLASS.join(", ")
        ),
    ))
}

/// `key` names an input of the table `t`: a number (float or integer), an element of a list
/// of numbers (`key[i]`) or such a list whole (a scale factor), as `key_path` reads it.
pub fn is_input_key(t: &toml::Table, key: &str) -> bool {
    key_path(t, key).is_some()
}
