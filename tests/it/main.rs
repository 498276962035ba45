//! Integration tests: one crate (one binary to build and link), a module per concern, and
//! shared helpers in [`common`].

mod common;

mod bad_input;
mod calibrate;
mod components;
mod cpu_batch;
mod cycles;
mod energy;
mod fit_generator;
mod fleet;
mod fuzz_inputs;
mod fuzz_logs;
mod gpu_equivalence;
mod gpu_sweep;
mod gpx;
mod ledger;
mod logs;
mod multi_case;
mod optim;
mod options;
mod outputs;
mod plot_layout;
mod plots;
mod presets;
mod properties;
mod report_html;
mod shader_validation;
mod simd_cpu;
mod simd_sweep;
mod strict_inputs;
mod study;
mod sweep;
mod sweep_verify;
mod synth;
mod uncertainty;
mod validate_log;
