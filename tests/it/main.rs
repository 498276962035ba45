//! Integration tests: one crate (one binary to build and link), a module per concern, and
//! shared helpers in [`common`].

mod common;

mod bad_input;
mod calibrate;
mod components;
mod cpu_batch;
mod cycles;
mod depends;
mod energy;
mod energy_flow;
mod fit_generator;
mod fleet;
mod fleet_analysis;
mod fleet_report;
mod fleet_sweep;
mod fuzz_inputs;
mod fuzz_logs;
mod gpu_compare;
mod gpu_equivalence;
mod gpu_f64;
mod gpu_host;
mod gpu_multi_case;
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
mod simulate_cli;
mod strict_inputs;
mod study;
mod sweep;
mod sweep_verify;
mod synth;
mod uncertainty;
mod validate_log;
