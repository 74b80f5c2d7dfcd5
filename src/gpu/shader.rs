//! The WGSL model: its files (the mirror of `src/model/`), assembled in one fixed order into a
//! single module, validated with naga, and the struct layouts naga computes for it.

/// The shader files, in assembly order (WGSL resolves module-scope names in any order; this
/// order keeps error line numbers stable).
pub const SHADER_FILES: &[(&str, &str)] = &[
    ("params.wgsl", include_str!("../../shaders/params.wgsl")),
    ("outputs.wgsl", include_str!("../../shaders/outputs.wgsl")),
    (
        "constants.wgsl",
        include_str!("../../shaders/constants.wgsl"),
    ),
    ("tableaux.wgsl", include_str!("../../shaders/tableaux.wgsl")),
    ("real.wgsl", include_str!("../../shaders/real.wgsl")),
    ("state.wgsl", include_str!("../../shaders/state.wgsl")),
    ("curve.wgsl", include_str!("../../shaders/curve.wgsl")),
    ("rails.wgsl", include_str!("../../shaders/rails.wgsl")),
    (
        "suspension.wgsl",
        include_str!("../../shaders/suspension.wgsl"),
    ),
    ("tyre.wgsl", include_str!("../../shaders/tyre.wgsl")),
    ("abs.wgsl", include_str!("../../shaders/abs.wgsl")),
    ("fuzzy.wgsl", include_str!("../../shaders/fuzzy.wgsl")),
    ("vehicle.wgsl", include_str!("../../shaders/vehicle.wgsl")),
    ("occupant.wgsl", include_str!("../../shaders/occupant.wgsl")),
    ("scenario.wgsl", include_str!("../../shaders/scenario.wgsl")),
    (
        "controller.wgsl",
        include_str!("../../shaders/controller.wgsl"),
    ),
    ("dopri.wgsl", include_str!("../../shaders/dopri.wgsl")),
    ("bs3.wgsl", include_str!("../../shaders/bs3.wgsl")),
    ("rk4.wgsl", include_str!("../../shaders/rk4.wgsl")),
    ("criteria.wgsl", include_str!("../../shaders/criteria.wgsl")),
    ("risk.wgsl", include_str!("../../shaders/risk.wgsl")),
    ("history.wgsl", include_str!("../../shaders/history.wgsl")),
    ("sim.wgsl", include_str!("../../shaders/sim.wgsl")),
    ("schedule.wgsl", include_str!("../../shaders/schedule.wgsl")),
    ("observe.wgsl", include_str!("../../shaders/observe.wgsl")),
    ("events.wgsl", include_str!("../../shaders/events.wgsl")),
    (
        "integrate.wgsl",
        include_str!("../../shaders/integrate.wgsl"),
    ),
    ("kernel.wgsl", include_str!("../../shaders/kernel.wgsl")),
];

/// The assembled module source.
pub fn kernel_source() -> String {
    let mut s = String::new();
    for (name, text) in SHADER_FILES {
        s.push_str(&format!("// ---- {name} ----\n"));
        s.push_str(text);
        s.push('\n');
    }
    s
}

/// Which file and line of `SHADER_FILES` a line of the assembled source comes from.
pub fn locate_line(line: usize) -> Option<(&'static str, usize)> {
    let mut start = 1;
    for (name, text) in SHADER_FILES {
        let lines = 1 + text.lines().count() + 1;
        if line < start + lines {
            return Some((name, line.saturating_sub(start)));
        }
        start += lines;
    }
    None
}

/// Parse and validate WGSL with naga; the error names the shader file and line.
pub fn validate_wgsl(src: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(src).map_err(|e| {
        describe(
            src,
            e.location(src).map(|l| l.line_number),
            e.emit_to_string(src),
        )
    })?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| {
        let line = e
            .spans()
            .next()
            .map(|(span, _)| span.location(src).line_number);
        describe(src, line, e.emit_to_string(src))
    })?;
    Ok(module)
}

fn describe(_src: &str, line: Option<u32>, detail: String) -> String {
    match line.and_then(|l| locate_line(l as usize)) {
        Some((file, l)) => format!("shaders/{file}:{l}: {detail}"),
        None => detail,
    }
}

/// One struct member as naga lays it out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MemberLayout {
    pub name: String,
    pub offset: u32,
    pub size: u32,
}

/// The named struct's members and its total size (span), per naga's layouter.
pub fn struct_layout(module: &naga::Module, name: &str) -> Option<(Vec<MemberLayout>, u32)> {
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).ok()?;
    module.types.iter().find_map(|(_, ty)| match &ty.inner {
        naga::TypeInner::Struct { members, span } if ty.name.as_deref() == Some(name) => Some((
            members
                .iter()
                .map(|m| MemberLayout {
                    name: m.name.clone().unwrap_or_default(),
                    offset: m.offset,
                    size: layouter[m.ty].size,
                })
                .collect(),
            *span,
        )),
        _ => None,
    })
}
