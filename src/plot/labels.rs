//! Axis labels from the files' own names: a column's unit is its name's suffix (`decel_g`,
//! `pitch_acc_degps2`) or the `unit` column the statistics carry; the catalogue's unit strings
//! (`metrics::Unit`) become what a reader expects on an axis (°/s², not deg/s^2).

use crate::catalogue::Unit;

/// Name suffixes and their units, longest first so `_degps2` wins over `_deg`.
const SUFFIXES: [(&str, &str); 19] = [
    ("_degps2", "deg/s^2"),
    ("_radps2", "rad/s^2"),
    ("_degps", "deg/s"),
    ("_radps", "rad/s"),
    ("_nmprad", "N m/rad"),
    ("_nspm", "N s/m"),
    ("_npm", "N/m"),
    ("_kmh", "km/h"),
    ("_mps", "m/s"),
    ("_kgm2", "kg m^2"),
    ("_kg", "kg"),
    ("_kn", "kN"),
    ("_nm", "N m"),
    ("_deg", "deg"),
    ("_n", "N"),
    ("_m", "m"),
    ("_s", "s"),
    ("_g", "g"),
    ("_j", "J"),
];

/// The unit a column's name declares (`None`: dimensionless or not declared).
pub fn unit_of(name: &str) -> Option<&'static str> {
    SUFFIXES
        .iter()
        .find(|(s, _)| name.ends_with(s))
        .map(|(_, u)| *u)
}

/// A unit as an axis shows it.
pub fn pretty_unit(unit: &str) -> String {
    match unit {
        u if u == Unit::Deg.as_str() => "°".into(),
        u if u == Unit::Degps2.as_str() => "°/s²".into(),
        "deg/s" => "°/s".into(),
        u if u == Unit::Radps2.as_str() => "rad/s²".into(),
        "kg m^2" => "kg m²".into(),
        u => u.replace("^2", "²"),
    }
}

/// `quantity (unit)`, or the quantity alone for dimensionless values and counts.
pub fn with_unit(quantity: &str, unit: Option<&str>) -> String {
    match unit {
        None | Some("") | Some("-") | Some("bool") => quantity.to_string(),
        Some(u) => format!("{quantity} ({})", pretty_unit(u)),
    }
}

/// A column's label: its name and its unit (`hic15`, `peak_decel_g (g)`).
pub fn column_label(name: &str, unit: Option<&str>) -> String {
    with_unit(name, unit.or_else(|| unit_of(name)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suffixes_name_units_and_the_longest_wins() {
        assert_eq!(unit_of("pitch_acc_degps2"), Some("deg/s^2"));
        assert_eq!(unit_of("pitch_deg"), Some("deg"));
        assert_eq!(unit_of("decel_g"), Some("g"));
        assert_eq!(unit_of("rail_upper_force_n"), Some("N"));
        assert_eq!(unit_of("belt_total_stiffness_npm"), Some("N/m"));
        assert_eq!(unit_of("impact_speed_kmh"), Some("km/h"));
        assert_eq!(unit_of("hic15"), None);
        assert_eq!(
            column_label("chest_acc_degps2", None),
            "chest_acc_degps2 (°/s²)"
        );
        assert_eq!(column_label("bric", Some("-")), "bric");
        assert_eq!(
            column_label("p_head_ais3_hic", Some("probability")),
            "p_head_ais3_hic (probability)"
        );
    }
}
