//! The valid range of every numeric model key, declared once beside its field in the schema
//! (`config_section!`): config validation, the sweep's up-front check of each input's support,
//! the error messages and docs/CONFIG_KEYS.md all come from `KEY_RANGES`.
//!
//! The ranges are plausibility limits for a passenger car in a frontal barrier crash, wide
//! enough for any sensitivity study of such a car, narrow enough that a typo (1e6 km/h, 1e-9 kg,
//! a stiffness in the wrong unit) is refused instead of integrated into "ok" nonsense.
//! Structural rules (breakpoints increasing, steps nesting, windows fitting the ring buffers,
//! unique names) stay in `config::validate`.

use super::schema::Config;

/// One end of a range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    Incl(f64),
    Excl(f64),
}

/// How a key is read off a parsed config.
#[derive(Clone, Copy)]
pub enum Get {
    One(fn(&Config) -> f64),
    /// Every element of a list (breakpoint tables).
    Each(fn(&Config) -> &[f64]),
}

#[derive(Clone, Copy)]
pub struct KeyRange {
    pub key: &'static str,
    pub unit: &'static str,
    pub lo: End,
    pub hi: End,
    /// Whole numbers only (the config field is an integer).
    pub integer: bool,
    pub get: Get,
}

impl KeyRange {
    pub fn contains(&self, v: f64) -> bool {
        let above = match self.lo {
            End::Incl(lo) => v >= lo,
            End::Excl(lo) => v > lo,
        };
        let below = match self.hi {
            End::Incl(hi) => v <= hi,
            End::Excl(hi) => v < hi,
        };
        above && below && v.is_finite()
    }

    /// Whether every value of [lo, hi] is valid (the support of a bounded distribution).
    /// The ends' values (whether or not each is included).
    pub fn bounds(&self) -> (f64, f64) {
        let value = |e: End| match e {
            End::Incl(v) | End::Excl(v) => v,
        };
        (value(self.lo), value(self.hi))
    }

    pub fn contains_interval(&self, lo: f64, hi: f64) -> bool {
        self.contains(lo) && self.contains(hi)
    }

    /// `[300, 5000] kg`, `(0, 200] km/h`.
    pub fn describe(&self) -> String {
        let (l, lo) = match self.lo {
            End::Incl(v) => ('[', v),
            End::Excl(v) => ('(', v),
        };
        let (h, hi) = match self.hi {
            End::Incl(v) => (']', v),
            End::Excl(v) => (')', v),
        };
        let unit = if self.unit == "-" {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!("{l}{}, {}{h}{unit}", short_value(lo), short_value(hi))
    }

    /// The values of this key in a config.
    pub fn values(&self, c: &Config) -> Vec<f64> {
        match self.get {
            Get::One(f) => vec![f(c)],
            Get::Each(f) => f(c).to_vec(),
        }
    }
}

/// A value as messages and docs show it (`1e-7`, `1e300`: no runs of zeros).
pub fn short_value(v: f64) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl End {
    /// `ge`/`le` include the bound, `gt`/`lt` exclude it (as `config_section!` writes them).
    pub const fn op(op: &str, v: f64) -> End {
        match op.as_bytes() {
            [b'g' | b'l', b'e'] => End::Incl(v),
            _ => End::Excl(v),
        }
    }
}

/// A config section's struct with each numeric field's valid range declared beside it:
/// `pub mass_kg: f64 [ge 300.0, le 5000.0, "kg"],` (`int` before the bounds for whole
/// numbers). Generates the struct and `ranges()`, the section's entries of `KEY_RANGES`.
#[macro_export]
#[doc(hidden)]
macro_rules! config_section {
    (
        $(#[$m:meta])*
        pub struct $name:ident in $sec:ident {
            $( $(#[$fm:meta])* pub $f:ident : $t:ty $([$($r:tt)*])? ),* $(,)?
        }
    ) => {
        $(#[$m])*
        pub struct $name {
            $( $(#[$fm])* pub $f: $t ),*
        }

        impl $name {
            /// The valid ranges of this section's numeric keys.
            #[allow(unused_mut, clippy::vec_init_then_push)]
            pub fn ranges() -> Vec<$crate::config::ranges::KeyRange> {
                let mut v = Vec::new();
                $( $crate::config_section!(@range v, $sec, $f $(, $($r)*)?); )*
                v
            }
        }
    };
    (@range $v:ident, $sec:ident, $f:ident) => {};
    (@range $v:ident, $sec:ident, $f:ident, int $lo:ident $l:expr, $hi:ident $h:expr, $unit:literal) => {
        $crate::config_section!(@push $v, $sec, $f, true, $lo $l, $hi $h, $unit)
    };
    (@range $v:ident, $sec:ident, $f:ident, $lo:ident $l:expr, $hi:ident $h:expr, $unit:literal) => {
        $crate::config_section!(@push $v, $sec, $f, false, $lo $l, $hi $h, $unit)
    };
    (@push $v:ident, $sec:ident, $f:ident, $int:expr, $lo:ident $l:expr, $hi:ident $h:expr, $unit:literal) => {
        $v.push($crate::config::ranges::KeyRange {
            key: concat!(stringify!($sec), ".", stringify!($f)),
            unit: $unit,
            lo: $crate::config::ranges::End::op(stringify!($lo), $l),
            hi: $crate::config::ranges::End::op(stringify!($hi), $h),
            integer: $int,
            get: $crate::config::ranges::Get::One(|c: &$crate::config::Config| c.$sec.$f as f64),
        })
    };
}

/// Every numeric key of a model config, in config order (risk-curve coefficients and limit
/// values excepted: they are checked for being finite, their sensible ranges depend on the
/// curve). Each section declares its keys' ranges beside its fields (`schema.rs`).
pub static KEY_RANGES: std::sync::LazyLock<Vec<KeyRange>> = std::sync::LazyLock::new(|| {
    use super::schema::*;
    [
        Schedule::ranges(),
        Scenario::ranges(),
        Vehicle::ranges(),
        Suspension::ranges(),
        Rails::ranges(),
        rail_curve_ranges(),
        Bumper::ranges(),
        Tyre::ranges(),
        Abs::ranges(),
        Upc::ranges(),
        Occupant::ranges(),
        Restraints::ranges(),
        Seat::ranges(),
        CriteriaConfig::ranges(),
    ]
    .concat()
});

/// The range of a dotted key, if it has one.
pub fn range_of(key: &str) -> Option<&'static KeyRange> {
    KEY_RANGES.iter().find(|r| r.key == key)
}

/// The table as Markdown (docs/CONFIG_KEYS.md; a test proves the file current).
pub fn markdown() -> String {
    let mut s = String::from(
        "# Valid ranges of the model config keys\n\n\
         Generated from the config schema (`CRASHSWEEP_BLESS=1 cargo test --test integration config_keys` \
         rewrites it; the ranges are declared beside the fields in `src/config/schema.rs`). A config value, a `--set` override or a sweep input's support outside \
         its key's range is refused with exit code 2 before anything runs. `[a, b]` includes \
         both ends, `(a, b]` excludes a. Values, units and provenance of the defaults: \
         `configs/paper.toml`.\n\n| key | valid range | whole numbers |\n|---|---|---|\n",
    );
    for r in KEY_RANGES.iter() {
        s.push_str(&format!(
            "| `{}` | {} | {} |\n",
            r.key,
            r.describe(),
            if r.integer { "yes" } else { "" }
        ));
    }
    s
}
