//! The kernel's source and pipelines: the WGSL handed to wgpu is the prelude generated from
//! [`super::layout`] for one precision (the alias `real`, the switch `COMPENSATED`, every
//! GPU struct and shared constant), then `shaders/evaluate.wgsl` (bindings, the step, the
//! entry point), then `shaders/support.wgsl`. The two `.wgsl` files are the same text for
//! float32 and float64; each precision's module gives two pipelines that differ in the
//! override constant `LEDGER`.

use super::layout::{Precision, wgsl_prelude};

/// The kernel's step and entry point, `shaders/evaluate.wgsl`.
pub const EVALUATE_WGSL: &str = include_str!("../../../shaders/evaluate.wgsl");
/// The kernel's support functions, `shaders/support.wgsl`.
pub const SUPPORT_WGSL: &str = include_str!("../../../shaders/support.wgsl");
/// Entry point of the kernel.
pub const ENTRY_POINT: &str = "simulate_design";
/// The kernel's pipeline-overridable constant that compiles the energy ledger in.
pub const LEDGER_OVERRIDE: &str = "LEDGER";

/// The kernel source handed to wgpu for `precision`: the prelude generated from `layout`
/// (float type, structs, shared constants), then `shaders/evaluate.wgsl`, then
/// `shaders/support.wgsl`.
pub fn shader_source(precision: Precision) -> String {
    let mut s = wgsl_prelude(precision);
    s += EVALUATE_WGSL;
    s += "\n";
    s += SUPPORT_WGSL;
    s
}

/// The compute pipeline with the override `LEDGER` set to `ledger`.
pub fn make_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    precision: Precision,
    ledger: bool,
) -> wgpu::ComputePipeline {
    let constants = [(LEDGER_OVERRIDE, if ledger { 1.0 } else { 0.0 })];
    let label = format!(
        "evaluate {}{}",
        precision.name(),
        if ledger { "+ledger" } else { "" }
    );
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(&label),
        layout: Some(layout),
        module,
        entry_point: Some(ENTRY_POINT),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        },
        cache: None,
    })
}
