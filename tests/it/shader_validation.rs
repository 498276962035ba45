//! The assembled WGSL kernel (generated prelude + `shaders/*.wgsl`) parses and validates with
//! naga (no device needed), in float32 and float64, with the ledger override off and on;
//! every struct that crosses to the GPU has the same size, field names, offsets and WGSL
//! types as its Rust definition in `raps::eval::gpu::layout::{single, double}` (all come
//! from one `gpu_structs!`), and the kernel holds every shared constant with the Rust value.

use naga::valid::{Capabilities, ValidationFlags, Validator};
use raps::eval::gpu::kernel::{
    ENTRY_POINT, EVALUATE_WGSL, LEDGER_OVERRIDE, SUPPORT_WGSL, shader_source,
};
use raps::eval::gpu::layout::{Precision, SHARED_CONSTS, WORKGROUP_SIZE, all_structs};

fn module(src: &str) -> naga::Module {
    naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
}

/// The capabilities a precision's kernel needs (float64: `SHADER_F64`).
fn caps(p: Precision) -> Capabilities {
    match p {
        Precision::F32 => Capabilities::empty(),
        Precision::F64 => Capabilities::FLOAT64,
    }
}

fn validate(m: &naga::Module, src: &str, p: Precision) -> naga::valid::ModuleInfo {
    let mut v = Validator::new(ValidationFlags::all(), caps(p));
    v.validate(m)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
}

#[test]
fn shader_parses_and_validates_in_both_precisions_with_and_without_the_ledger() {
    for p in Precision::ALL {
        let src = shader_source(p);
        let m = module(&src);
        let info = validate(&m, &src, p);
        let ep = m
            .entry_points
            .iter()
            .find(|e| e.name == ENTRY_POINT)
            .expect("entry point present");
        assert_eq!(ep.stage, naga::ShaderStage::Compute);
        assert_eq!(ep.workgroup_size, [WORKGROUP_SIZE, 1, 1]);
        assert!(
            m.overrides
                .iter()
                .any(|(_, o)| o.name.as_deref() == Some(LEDGER_OVERRIDE)),
            "override {LEDGER_OVERRIDE} declared"
        );
        // Both pipelines: the override resolved to each value, then validated again.
        for value in [0.0, 1.0] {
            let mut constants = naga::back::PipelineConstants::default();
            constants.insert(LEDGER_OVERRIDE.to_string(), value);
            let (resolved, _) = naga::back::pipeline_constants::process_overrides(
                &m,
                &info,
                Some((naga::ShaderStage::Compute, ENTRY_POINT)),
                &constants,
            )
            .unwrap_or_else(|e| panic!("{p} LEDGER = {value}: {e}"));
            Validator::new(ValidationFlags::all(), caps(p))
                .validate(&resolved)
                .unwrap_or_else(|e| panic!("{p} LEDGER = {value}: {}", e.emit_to_string(&src)));
        }
    }
}

/// The float64 kernel does not validate without the float64 capability (so an adapter
/// without `SHADER_F64` never gets it), and both precisions come from the same `.wgsl`
/// text: only the generated prelude differs.
#[test]
fn one_kernel_text_for_both_precisions() {
    let f32_src = shader_source(Precision::F32);
    let f64_src = shader_source(Precision::F64);
    let body = format!("{EVALUATE_WGSL}\n{SUPPORT_WGSL}");
    assert!(f32_src.ends_with(&body) && f64_src.ends_with(&body));
    assert!(f64_src.contains("alias real = f64;") && f32_src.contains("alias real = f32;"));
    let m = module(&f64_src);
    assert!(
        Validator::new(ValidationFlags::all(), Capabilities::empty())
            .validate(&m)
            .is_err()
    );
    // The .wgsl files use `real` for every float: no float type is named in code.
    for text in [EVALUATE_WGSL, SUPPORT_WGSL] {
        for pat in [": f32", ": f64", "<f32", "<f64", "f32(", "f64("] {
            let code = text.lines().filter(|l| !l.trim_start().starts_with("//"));
            assert!(
                code.clone().all(|l| !l.contains(pat)),
                "a .wgsl file names a float type ({pat})"
            );
        }
    }
}

/// The `.wgsl` files declare none of the generated structs or constants themselves.
#[test]
fn shader_files_do_not_redeclare_the_generated_prelude() {
    for (file, text) in [
        ("evaluate.wgsl", EVALUATE_WGSL),
        ("support.wgsl", SUPPORT_WGSL),
    ] {
        for s in all_structs(Precision::F32) {
            assert!(
                !text.contains(&format!("struct {} {{", s.name)),
                "{file} declares struct {}",
                s.name
            );
        }
        assert!(
            !text.contains("struct Pair {"),
            "{file} declares struct Pair"
        );
        for (name, _) in SHARED_CONSTS {
            assert!(
                !text.contains(&format!("const {name}:")),
                "{file} declares const {name}"
            );
        }
    }
}

#[test]
fn wgsl_struct_layouts_match_rust() {
    for p in Precision::ALL {
        struct_layouts_match(p);
    }
}

fn struct_layouts_match(p: Precision) {
    let src = shader_source(p);
    let m = module(&src);
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(m.to_ctx()).expect("layout");
    let structs = all_structs(p);
    assert!(structs.len() >= 9);
    for s in structs {
        let (handle, ty) = m
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(s.name))
            .unwrap_or_else(|| panic!("WGSL struct {} missing", s.name));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{} is not a struct", s.name);
        };
        assert_eq!(
            layouter[handle].size as usize, s.size,
            "{p} {}: WGSL size vs Rust size",
            s.name
        );
        assert_eq!(
            *span as usize, s.size,
            "{p} {}: WGSL span vs Rust size",
            s.name
        );
        let wgsl: Vec<(String, usize)> = members
            .iter()
            .map(|mb| (mb.name.clone().unwrap_or_default(), mb.offset as usize))
            .collect();
        let rust: Vec<(String, usize)> = s
            .fields
            .iter()
            .map(|f| (f.name.to_string(), f.offset))
            .collect();
        assert_eq!(
            wgsl, rust,
            "{p} {}: WGSL members (name, offset) vs Rust fields",
            s.name
        );
        // WGSL types as declared: each member's type has the size the Rust field spans.
        for (i, mb) in members.iter().enumerate() {
            let end = s.fields.get(i + 1).map_or(s.size, |f| f.offset);
            let size = m.types[mb.ty].inner.size(m.to_ctx()) as usize;
            assert!(
                size <= end - s.fields[i].offset,
                "{}.{}: WGSL type {} is {size} bytes",
                s.name,
                s.fields[i].name,
                s.fields[i].wgsl
            );
        }
    }
}

/// Every shared constant is in the kernel with its Rust value (step flags, generator modes,
/// regen rules, workgroup size, design flags).
#[test]
fn shared_constants_match_rust() {
    let src = shader_source(Precision::F32);
    let m = module(&src);
    for (name, want) in SHARED_CONSTS {
        let (_, c) = m
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("WGSL const {name} missing"));
        let got = match m.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("{name}: not a u32 literal: {e:?}"),
        };
        assert_eq!(got, *want, "{name}");
    }
    let names: Vec<&str> = SHARED_CONSTS.iter().map(|c| c.0).collect();
    for want in [
        "STEP_MOVING",
        "STEP_REGEN_SPEED",
        "STEP_DELAY_IDLE",
        "MODE_OFF",
        "MODE_REGEN",
        "MODE_ENGINE",
        "REGEN_SURPLUS",
        "REGEN_WHEEL_ONLY",
        "WORKGROUP_SIZE",
        "FLAG_NO_ROOT",
        "FLAG_OVERLOAD",
    ] {
        assert!(names.contains(&want), "{want} not shared");
    }
    assert_eq!(
        raps::eval::gpu::layout::MODE_REGEN,
        raps::sim::trace::GenMode::Regen as u32
    );
    assert_eq!(
        raps::eval::gpu::layout::FLAG_OVERLOAD,
        raps::sim::flag::OVERLOAD
    );
}
