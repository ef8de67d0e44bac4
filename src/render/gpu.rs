//! The offscreen device: a software adapter by default, a real GPU on request.

use crate::error::{Error, Result};

/// Which adapter to render on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AdapterChoice {
    /// A CPU adapter (Mesa lavapipe through Vulkan, or llvmpipe through GL): the same pixels on
    /// every machine with the same Mesa.
    #[default]
    Software,
    /// A hardware GPU.
    Gpu,
    /// Whatever wgpu prefers (a GPU if there is one).
    Auto,
}

/// What to tell a user who has no adapter at all.
pub const NO_ADAPTER_HELP: &str = "no graphics adapter found: install Mesa's software Vulkan driver \
     (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`), or make sure Mesa's EGL (libegl1) is \
     present for the GL fallback";

/// A device and its queue, with what was picked.
pub struct Gpu {
    /// The device frames are drawn on.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says it is.
    pub info: wgpu::AdapterInfo,
    /// The adapter.
    pub adapter: wgpu::Adapter,
}

fn instance() -> wgpu::Instance {
    // `with_env` honours WGPU_BACKEND=vulkan|gl and friends.
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle().with_env())
}

/// A one-line description of an adapter.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!(
        "{} ({:?}, {:?}, driver {} {})",
        info.name, info.backend, info.device_type, info.driver, info.driver_info
    )
}

/// Every adapter wgpu can see, described.
pub fn list_adapters() -> Vec<String> {
    let instance = instance();
    pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
        .iter()
        .map(|a| describe(&a.get_info()))
        .collect()
}

impl Gpu {
    /// Waits until the adapter has done the submission `index`.
    pub fn wait(&self, index: wgpu::SubmissionIndex) -> Result<()> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map(|_| ())
            .map_err(|e| Error::Render(format!("waiting for the adapter: {e}")))
    }

    /// Opens the adapter of `choice`; no adapter → an error naming the package that provides one.
    pub fn new(choice: AdapterChoice) -> Result<Self> {
        let instance = instance();
        let adapter = match choice {
            AdapterChoice::Software => request(&instance, true, wgpu::PowerPreference::None)
                .filter(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
                .or_else(|| software_fallback(&instance)),
            AdapterChoice::Gpu => request(&instance, false, wgpu::PowerPreference::HighPerformance)
                .filter(|a| a.get_info().device_type != wgpu::DeviceType::Cpu),
            AdapterChoice::Auto => {
                request(&instance, false, wgpu::PowerPreference::HighPerformance)
            }
        };
        let Some(adapter) = adapter else {
            let message = match choice {
                AdapterChoice::Gpu => {
                    "no hardware GPU adapter found (use --adapter software to render on the CPU)"
                        .to_string()
                }
                _ => NO_ADAPTER_HELP.to_string(),
            };
            return Err(Error::Render(message));
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("pathreel"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| Error::Render(format!("cannot open the adapter: {e}")))?;
        Ok(Gpu {
            info: adapter.get_info(),
            device,
            queue,
            adapter,
        })
    }

    /// The largest MSAA sample count ≤ `wanted` that the adapter supports for our formats.
    pub fn sample_count(&self, format: wgpu::TextureFormat, wanted: u32) -> u32 {
        let colour = self.adapter.get_texture_format_features(format).flags;
        let depth = self
            .adapter
            .get_texture_format_features(super::DEPTH_FORMAT)
            .flags;
        [16, 8, 4, 2]
            .into_iter()
            .find(|&n| {
                n <= wanted && colour.sample_count_supported(n) && depth.sample_count_supported(n)
            })
            .unwrap_or(1)
    }
}

fn request(
    instance: &wgpu::Instance,
    force_fallback_adapter: bool,
    power_preference: wgpu::PowerPreference,
) -> Option<wgpu::Adapter> {
    pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference,
        force_fallback_adapter,
        compatible_surface: None,
        apply_limit_buckets: false,
    }))
    .ok()
}

/// Any CPU adapter, Vulkan first, when `force_fallback_adapter` finds none (some drivers do not
/// report themselves as the fallback).
fn software_fallback(instance: &wgpu::Instance) -> Option<wgpu::Adapter> {
    let mut adapters: Vec<wgpu::Adapter> =
        pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
            .into_iter()
            .filter(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
            .collect();
    adapters.sort_by_key(|a| a.get_info().backend != wgpu::Backend::Vulkan);
    adapters.into_iter().next()
}
