//! The wgpu side, part one: adapter and device (with `SHADER_F64` and the timestamp
//! features where the adapter has them), the bind-group layouts, the kernel modules and
//! pipelines of each precision (float32, and float64 where supported; the ledger variants
//! built on first use), and the batch's case tables on the device (cached by the cases'
//! ids). Chunk buffers, dispatch and readback are in [`super::dispatch`].
//!
//! Errors are caught three ways and returned as [`EvalError`]s: error scopes around every
//! call that creates or submits something (out of memory, validation), an uncaptured-error
//! handler (anything else, recorded instead of wgpu's default panic), and the device-lost
//! callback.

use super::kernel::{make_pipeline, shader_source};
use super::layout::{Precision, double as d};
use super::records::CaseTables;
use crate::eval::EvalError;
use crate::sim::Case;
use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::{Arc, Mutex};
use wgpu::util::DeviceExt;

/// One set of chunk buffers, reused and grown.
pub struct Slot {
    /// Bytes each buffer holds.
    pub(super) designs_bytes: u64,
    pub(super) states_bytes: u64,
    pub(super) ledgers_bytes: u64,
    pub(super) segments: u32,
    /// Stride of the dispatch uniforms (the adapter's uniform offset alignment).
    pub(super) stride: u64,
    pub(super) dispatch: wgpu::Buffer,
    pub(super) designs: wgpu::Buffer,
    pub(super) states: wgpu::Buffer,
    pub(super) ledgers: wgpu::Buffer,
    pub(super) readback: wgpu::Buffer,
    pub(super) readback_bytes: u64,
    pub(super) queries: Option<(wgpu::QuerySet, wgpu::Buffer)>,
    pub(super) bind_group: wgpu::BindGroup,
}

/// Case sets kept on the device at once (oldest evicted first).
const CASE_SETS: usize = 8;

/// A batch's cases on the device: the four tables and their bind group.
pub struct CaseSet {
    key: (Precision, Vec<u64>),
    pub bind_group: wgpu::BindGroup,
    /// Steps of each case, in the batch's case order.
    pub n_steps: Arc<Vec<u32>>,
    pub max_steps: u32,
    _buffers: [wgpu::Buffer; 4],
}

/// Shared state written by wgpu callbacks.
#[derive(Default)]
pub struct Health {
    pub lost: Option<String>,
    pub uncaptured: Vec<String>,
}

/// Which GPU-side timers the device offers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timers {
    /// Timestamps at the start and end of compute passes (`TIMESTAMP_QUERY`).
    pub passes: bool,
    /// Timestamps between commands of an encoder (`TIMESTAMP_QUERY_INSIDE_ENCODERS`): the
    /// readback copy is timed on the GPU too.
    pub encoders: bool,
    /// Nanoseconds per timestamp tick.
    pub period_ns: f64,
}

pub struct Context {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    /// The adapter's features (all of them, for reports).
    pub adapter_features: wgpu::Features,
    /// Whether the float64 kernel can run (`SHADER_F64` enabled on the device).
    pub f64_ok: bool,
    pub timers: Timers,
    pipeline_layout: wgpu::PipelineLayout,
    case_layout: wgpu::BindGroupLayout,
    pub batch_layout: wgpu::BindGroupLayout,
    modules: HashMap<Precision, wgpu::ShaderModule>,
    pipelines: HashMap<(Precision, bool), wgpu::ComputePipeline>,
    case_sets: Vec<CaseSet>,
    /// The two chunk buffer sets (double buffering).
    pub slots: [Option<Slot>; 2],
    health: Arc<Mutex<Health>>,
}

/// Ranks adapter types: discrete first (high performance), CPU rasterisers last.
fn type_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

fn storage_entry(binding: u32, read_only: bool, min: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(min),
        },
        count: None,
    }
}

pub fn lock(h: &Mutex<Health>) -> std::sync::MutexGuard<'_, Health> {
    h.lock().unwrap_or_else(|p| p.into_inner())
}

pub fn scope_error(e: wgpu::Error) -> EvalError {
    match e {
        wgpu::Error::OutOfMemory { .. } => EvalError::DeviceLost(format!("out of memory: {e}")),
        other => EvalError::Gpu(other.to_string()),
    }
}

/// Runs `f` inside validation and out-of-memory error scopes; the first error wins.
pub fn scoped<T>(device: &wgpu::Device, f: impl FnOnce() -> T) -> Result<T, EvalError> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let val = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    let v = pollster::block_on(val.pop());
    let o = pollster::block_on(oom.pop());
    match v.or(o) {
        Some(e) => Err(scope_error(e)),
        None => Ok(out),
    }
}

impl Context {
    /// Picks an adapter (discrete > integrated > virtual > other > CPU; `adapter` restricts
    /// to names containing that text, compared without case) and builds the device and the float32
    /// pipeline. With `software_ok` false, software rasterisers (device type CPU, e.g. Mesa
    /// lavapipe) are passed over: they are slower than the CPU backend.
    // long: wgpu's setup in its order: instance, adapter choice, device, shader, pipelines,
    // buffers.
    pub fn new(software_ok: bool, adapter: Option<&str>) -> Result<Context, EvalError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let mut adapters: Vec<wgpu::Adapter> =
            pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
                .into_iter()
                .filter(|a| {
                    a.get_downlevel_capabilities()
                        .flags
                        .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
                })
                .collect();
        if let Some(want) = adapter {
            let found: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
            let needle = want.to_lowercase();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&needle));
            if adapters.is_empty() {
                return Err(EvalError::NoAdapter(format!(
                    ": RAPS_GPU_ADAPTER={want:?} matches none of the adapters found ({})",
                    if found.is_empty() {
                        "none".to_string()
                    } else {
                        found.join(", ")
                    }
                )));
            }
        }
        adapters.sort_by_key(|a| type_rank(a.get_info().device_type));
        let software: Vec<String> = adapters
            .iter()
            .map(|a| a.get_info())
            .filter(|i| i.device_type == wgpu::DeviceType::Cpu)
            .map(|i| i.name)
            .collect();
        if !software_ok {
            adapters.retain(|a| a.get_info().device_type != wgpu::DeviceType::Cpu);
            if adapters.is_empty() && !software.is_empty() {
                return Err(EvalError::NoAdapter(format!(
                    " (only the software adapter {}, slower than the CPU backend; \
                     `--backend gpu` uses it)",
                    software.join(", ")
                )));
            }
        }
        let Some(adapter) = adapters.into_iter().next() else {
            return Err(EvalError::NoAdapter(
                " (no Vulkan adapter with compute shaders; install a GPU driver or Mesa lavapipe)"
                    .into(),
            ));
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let adapter_features = adapter.features();
        let wanted = wgpu::Features::SHADER_F64
            | wgpu::Features::TIMESTAMP_QUERY
            | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        let features = adapter_features & wanted;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("raps"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| EvalError::Gpu(format!("request_device on {}: {e}", info.name)))?;
        let passes = features.contains(wgpu::Features::TIMESTAMP_QUERY);
        let timers = Timers {
            passes,
            encoders: passes && features.contains(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS),
            period_ns: queue.get_timestamp_period() as f64,
        };

        let health = Arc::new(Mutex::new(Health::default()));
        {
            let h = health.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                lock(&h).uncaptured.push(e.to_string());
            }));
            let h = health.clone();
            device.set_device_lost_callback(move |reason, msg| {
                lock(&h).lost = Some(format!("{reason:?}: {msg}"));
            });
        }

        let (case_layout, batch_layout, pipeline_layout) = scoped(&device, || {
            let case_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("cases"),
                entries: &[
                    storage_entry(0, true, 0),
                    storage_entry(1, true, 0),
                    storage_entry(2, true, 0),
                    storage_entry(3, true, 0),
                ],
            });
            let batch_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("batch"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: true,
                            min_binding_size: NonZeroU64::new(size_of::<d::DispatchGpu>() as u64),
                        },
                        count: None,
                    },
                    storage_entry(1, true, 0),
                    storage_entry(2, false, 0),
                    storage_entry(3, false, 0),
                ],
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("evaluate"),
                bind_group_layouts: &[Some(&case_layout), Some(&batch_layout)],
                immediate_size: 0,
            });
            (case_layout, batch_layout, pipeline_layout)
        })?;
        let mut ctx = Context {
            device,
            queue,
            info,
            limits,
            adapter_features,
            f64_ok: features.contains(wgpu::Features::SHADER_F64),
            timers,
            pipeline_layout,
            case_layout,
            batch_layout,
            modules: HashMap::new(),
            pipelines: HashMap::new(),
            case_sets: Vec::new(),
            slots: [None, None],
            health,
        };
        ctx.pipeline(Precision::F32, false)?;
        Ok(ctx)
    }

    /// Whether the adapter is a software rasteriser (device type CPU, e.g. Mesa lavapipe).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// Whether the device was lost (callback fired).
    pub fn lost(&self) -> Option<String> {
        lock(&self.health).lost.clone()
    }

    pub fn take_uncaptured(&self) -> Vec<String> {
        std::mem::take(&mut lock(&self.health).uncaptured)
    }

    /// The pipeline of `precision` (with the ledger when `ledger`), built on first use.
    pub fn pipeline(
        &mut self,
        precision: Precision,
        ledger: bool,
    ) -> Result<wgpu::ComputePipeline, EvalError> {
        if let Some(p) = self.pipelines.get(&(precision, ledger)) {
            return Ok(p.clone());
        }
        if precision == Precision::F64 && !self.f64_ok {
            return Err(EvalError::Gpu(format!(
                "{} has no SHADER_F64: the float64 kernel cannot run",
                self.info.name
            )));
        }
        let device = self.device.clone();
        let module = match self.modules.get(&precision) {
            Some(m) => m.clone(),
            None => {
                // Built with naga's runtime checks (index clamping, loop bounding): measured
                // on lavapipe, the unchecked module was no faster.
                let m = scoped(&device, || {
                    device.create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some("evaluate.wgsl"),
                        source: wgpu::ShaderSource::Wgsl(shader_source(precision).into()),
                    })
                })
                .map_err(|e| EvalError::Gpu(format!("building the {precision} kernel: {e}")))?;
                self.modules.insert(precision, m.clone());
                m
            }
        };
        let p = scoped(&device, || {
            make_pipeline(&device, &self.pipeline_layout, &module, precision, ledger)
        })
        .map_err(|e| EvalError::Gpu(format!("building the {precision} pipeline: {e}")))?;
        self.pipelines.insert((precision, ledger), p.clone());
        Ok(p)
    }

    /// The largest binding or buffer the adapter allows, bytes.
    pub fn max_binding(&self) -> u64 {
        self.limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
    }

    /// Uploads `cases` as one case set in `precision` (cached by their ids; most recently
    /// used last) and returns it.
    pub fn case_set(
        &mut self,
        precision: Precision,
        cases: &[&Case],
    ) -> Result<&CaseSet, EvalError> {
        let key = (precision, cases.iter().map(|c| c.id).collect::<Vec<u64>>());
        if let Some(pos) = self.case_sets.iter().position(|c| c.key == key) {
            let c = self.case_sets.remove(pos);
            self.case_sets.push(c);
            return Ok(self.case_sets.last().expect("just pushed"));
        }
        let mut t = CaseTables::default();
        for c in cases {
            t.push(c)?;
        }
        let bytes = t.bytes(precision);
        let limit = self.max_binding();
        for (what, b) in [
            ("step table", &bytes.steps),
            ("case table", &bytes.cases),
            ("OCV table", &bytes.ocv),
        ] {
            if b.len() as u64 > limit {
                return Err(EvalError::Gpu(format!(
                    "{what} of {} bytes exceeds the adapter's storage-buffer limit ({limit})",
                    b.len()
                )));
            }
        }
        let n_steps: Vec<u32> = t.cases.iter().map(|c| c.n_steps).collect();
        let max_steps = n_steps.iter().copied().max().unwrap_or(0);
        let dev = &self.device;
        let layout = &self.case_layout;
        let (buffers, bind_group) = scoped(dev, || {
            let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
            let mk = |label: &str, contents: &[u8]| {
                dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage,
                })
            };
            let buffers = [
                mk("cases", &bytes.cases),
                mk("banks", &bytes.banks),
                mk("steps", &bytes.steps),
                mk("ocv values", &bytes.ocv),
            ];
            let entries: Vec<wgpu::BindGroupEntry> = buffers
                .iter()
                .enumerate()
                .map(|(i, b)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: b.as_entire_binding(),
                })
                .collect();
            let bind_group = dev.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("cases"),
                layout,
                entries: &entries,
            });
            (buffers, bind_group)
        })?;
        if self.case_sets.len() >= CASE_SETS {
            self.case_sets.remove(0);
        }
        self.case_sets.push(CaseSet {
            key,
            bind_group,
            n_steps: Arc::new(n_steps),
            max_steps,
            _buffers: buffers,
        });
        Ok(self.case_sets.last().expect("just pushed"))
    }

    /// Drops the chunk buffers (after a failed chunk; they are made again on the next one).
    pub fn discard_batch(&mut self) {
        self.slots = [None, None];
    }
}
