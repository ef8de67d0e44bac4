//! The GPU side of a frame: the scene shader's pipelines, the frame's targets (colour, depth,
//! multisampling, the map backdrop, the read-back buffer) and the scene pass.

use rapier3d::glamx::glam::Mat4;
use rapier3d::math::Vector;
use wgpu::util::DeviceExt;

use super::geometry::{self, Vertex, palette};
use super::scene::TraceRibbon;
use super::shadow;
use super::*;

pub(super) const SHADER: &str = include_str!("../../shaders/scene.wgsl");
pub(super) const UNIFORM_STRIDE: u64 = 256;
/// What is made once per device: the shader, the pipeline and the per-panel camera uniforms.
pub(super) struct ScenePipeline {
    /// For what is drawn in order: a fragment passes where it is as near as what is there.
    pub(super) pipeline: wgpu::RenderPipeline,
    /// The same with back faces culled: robots' parts that are closed solids.
    pub(super) solid_pipeline: wgpu::RenderPipeline,
    /// For drawing front to back: what is drawn in the reverse of the order it stands for,
    /// a fragment passing only where it is strictly nearer. That keeps what is seen (the
    /// nearest, and at a tie the later in the original order), while the ground, drawn last,
    /// is not shaded where walls, mud, the path or a trace cover it.
    pub(super) reversed_pipeline: wgpu::RenderPipeline,
    /// The same with back faces culled, for the worlds: closed, outward-wound shapes whose
    /// triangles are stored in reverse order (see [`reverse_triangles`]), the ground with its
    /// grid.
    pub(super) world_pipeline: wgpu::RenderPipeline,
    /// A map panel's world written to depth only, over its colour from the backdrop (where
    /// the adapter copies no depth texture).
    pub(super) world_depth_pipeline: wgpu::RenderPipeline,
    /// The same for what holds no ground (the chase views' tiles): no grid worked out.
    pub(super) tiles_pipeline: wgpu::RenderPipeline,
    /// Depth only, from the sun: draws a shadow map's casters.
    pub(super) shadow_pipeline: wgpu::RenderPipeline,
    /// The same with the faces turned from the sun culled, for closed solids.
    pub(super) solid_shadow_pipeline: wgpu::RenderPipeline,
    /// The shade patches: multiply what is drawn under them by the light that reaches there.
    pub(super) shade_pipeline: wgpu::RenderPipeline,
    /// Translucent unlit lines (MPPI's samples): blended over what is there, hiding nothing.
    pub(super) translucent_pipeline: wgpu::RenderPipeline,
    /// The shadow maps, their sampler and uniform (group 1 of the shade patches).
    pub(super) shadow_layout: wgpu::BindGroupLayout,
    pub(super) camera_buffer: wgpu::Buffer,
    pub(super) camera_bind_group: wgpu::BindGroup,
}

/// The camera slots after the panels': the walls' and the robots' shadow maps' sun.
pub(super) const SHADOW_SLOTS: usize = 2;

/// What one of the scene's pipelines draws with: its shader entries, blend, culling, depth
/// (format, write, test) and samples.
struct Stage<'a> {
    label: &'a str,
    layout: &'a wgpu::PipelineLayout,
    vertex: &'a str,
    fragment: Option<&'a str>,
    blend: Option<wgpu::BlendState>,
    cull_mode: Option<wgpu::Face>,
    depth: (wgpu::TextureFormat, bool, wgpu::CompareFunction),
    samples: u32,
    /// Whether it writes colour (a depth-only pass masks it).
    colour_writes: wgpu::ColorWrites,
}

impl ScenePipeline {
    pub(super) fn new(device: &wgpu::Device, samples: u32, panels: usize) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let camera_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<CameraUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&camera_layout)],
            immediate_size: 0,
        });
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4],
        };
        let shadow_map = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Texture {
                sample_type: wgpu::TextureSampleType::Depth,
                view_dimension: wgpu::TextureViewDimension::D2,
                multisampled: false,
            },
            count: None,
        };
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadows"),
            entries: &[
                shadow_map(0),
                shadow_map(1),
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 3,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(std::mem::size_of::<
                            shadow::ShadowUniform,
                        >() as u64),
                    },
                    count: None,
                },
            ],
        });
        let shade_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shade"),
            bind_group_layouts: &[Some(&camera_layout), Some(&shadow_layout)],
            immediate_size: 0,
        });
        // Every pipeline draws the scene's vertices; they differ in what they write and test.
        let make = |stage: Stage<'_>| {
            let targets = [Some(wgpu::ColorTargetState {
                format: COLOUR_FORMAT,
                blend: stage.blend,
                write_mask: stage.colour_writes,
            })];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(stage.label),
                layout: Some(stage.layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(stage.vertex),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertex_layout.clone())],
                },
                fragment: stage.fragment.map(|entry| wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    targets: &targets,
                }),
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode: stage.cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: stage.depth.0,
                    depth_write_enabled: Some(stage.depth.1),
                    depth_compare: Some(stage.depth.2),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: stage.samples,
                    ..Default::default()
                },
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::CompareFunction::{Less, LessEqual};
        // Everything but the worlds' ground is drawn without the grid's work.
        let scene = |cull_mode, compare| Stage {
            label: "scene",
            layout: &pipeline_layout,
            vertex: "vs_main",
            fragment: Some("fs_lit"),
            blend: None,
            cull_mode,
            depth: (DEPTH_FORMAT, true, compare),
            samples,
            colour_writes: wgpu::ColorWrites::ALL,
        };
        let reversed_pipeline = make(scene(None, Less));
        let tiles_pipeline = make(scene(Some(wgpu::Face::Back), Less));
        let world_pipeline = make(Stage {
            fragment: Some("fs_main"),
            ..scene(Some(wgpu::Face::Back), Less)
        });
        // The same triangles' depths alone, to the same bits (same vertices, same stage).
        let world_depth_pipeline = make(Stage {
            fragment: Some("fs_depth_only"),
            colour_writes: wgpu::ColorWrites::empty(),
            ..scene(Some(wgpu::Face::Back), Less)
        });
        let pipeline = make(scene(None, LessEqual));
        let solid_pipeline = make(scene(Some(wgpu::Face::Back), LessEqual));
        let shade_pipeline = make(Stage {
            label: "shade",
            layout: &shade_layout,
            fragment: Some("fs_shade"),
            // What is there, times the patch's colour.
            blend: Some(wgpu::BlendState {
                color: wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::Zero,
                    dst_factor: wgpu::BlendFactor::Src,
                    operation: wgpu::BlendOperation::Add,
                },
                alpha: wgpu::BlendComponent::REPLACE,
            }),
            // Seen where nothing stands in front of it; it hides nothing drawn after it.
            depth: (DEPTH_FORMAT, false, LessEqual),
            ..scene(None, LessEqual)
        });
        let translucent_pipeline = make(Stage {
            label: "translucent",
            fragment: Some("fs_translucent"),
            blend: Some(wgpu::BlendState::ALPHA_BLENDING),
            depth: (DEPTH_FORMAT, false, LessEqual),
            ..scene(None, LessEqual)
        });
        let shadow = |cull_mode| Stage {
            label: "shadow casters",
            vertex: "vs_shadow",
            fragment: None,
            depth: (shadow::SHADOW_FORMAT, true, LessEqual),
            samples: 1,
            ..scene(cull_mode, LessEqual)
        };
        let shadow_pipeline = make(shadow(None));
        let solid_shadow_pipeline = make(shadow(Some(wgpu::Face::Back)));

        let camera_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cameras"),
            size: UNIFORM_STRIDE * (panels + SHADOW_SLOTS) as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let camera_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cameras"),
            layout: &camera_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &camera_buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<CameraUniform>() as u64),
                }),
            }],
        });

        ScenePipeline {
            pipeline,
            reversed_pipeline,
            world_pipeline,
            world_depth_pipeline,
            shadow_pipeline,
            solid_shadow_pipeline,
            solid_pipeline,
            tiles_pipeline,
            shade_pipeline,
            translucent_pipeline,
            shadow_layout,
            camera_buffer,
            camera_bind_group,
        }
    }
}

/// What is made once per frame size: the colour, multisample and depth targets and the
/// read-back buffer (rows padded to the copy alignment).
pub(super) struct FrameTargets {
    pub(super) msaa_view: Option<wgpu::TextureView>,
    pub(super) resolve_texture: wgpu::Texture,
    pub(super) resolve_view: wgpu::TextureView,
    pub(super) depth_texture: wgpu::Texture,
    pub(super) depth_view: wgpu::TextureView,
    pub(super) readback: wgpu::Buffer,
    pub(super) padded_row: u32,
    /// With one sample a pixel, a map panel and an adapter that copies depth: what every frame
    /// starts from (sky, and each map panel's ground, walls, mud and path with their depths),
    /// drawn once and copied in.
    pub(super) backdrop: Option<Backdrop>,
}

/// The frame's unchanging part: colour and depth as they stand after the map panels' world is
/// drawn on the cleared frame. Copying it in is the same as clearing and drawing that world.
pub(super) struct Backdrop {
    pub(super) colour: wgpu::Texture,
    pub(super) depth: wgpu::Texture,
}

impl FrameTargets {
    pub(super) fn new(
        device: &wgpu::Device,
        width: u32,
        height: u32,
        samples: u32,
        backdrop: bool,
    ) -> Self {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, sample_count, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let backdrop = backdrop.then(|| {
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
            Backdrop {
                colour: texture("backdrop", COLOUR_FORMAT, 1, usage),
                depth: texture("backdrop depth", DEPTH_FORMAT, 1, usage),
            }
        });
        let resolve_texture = texture(
            "frame",
            COLOUR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
        );
        let msaa_view = (samples > 1).then(|| {
            texture(
                "frame msaa",
                COLOUR_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth_texture = texture(
            "depth",
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST,
        );
        let depth_view = depth_texture.create_view(&Default::default());
        let resolve_view = resolve_texture.create_view(&Default::default());
        let padded_row = (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        FrameTargets {
            msaa_view,
            resolve_texture,
            resolve_view,
            depth_texture,
            depth_view,
            readback,
            padded_row,
            backdrop,
        }
    }
}

/// How a scene pass starts and what it keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum PassKind {
    /// A frame drawn from scratch: cleared to the sky and the far plane.
    Cleared,
    /// A frame going on from the backdrop copied into it.
    OnBackdrop,
    /// A frame going on from the backdrop's colour copied into it, its depth cleared.
    OnBackdropColour,
    /// The backdrop itself: cleared, and its depth kept.
    Backdrop,
}

/// The scene's render pass on `colour` (and its resolve target) and `depth`.
pub(super) fn scene_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    (view, resolve_target): (&wgpu::TextureView, Option<&wgpu::TextureView>),
    depth: &wgpu::TextureView,
    kind: PassKind,
) -> wgpu::RenderPass<'e> {
    let sky = geometry::linear(palette::SKY);
    let sky = wgpu::Color {
        r: f64::from(sky[0]),
        g: f64::from(sky[1]),
        b: f64::from(sky[2]),
        a: 1.0,
    };
    let (colour_load, depth_load) = match kind {
        PassKind::Cleared | PassKind::Backdrop => {
            (wgpu::LoadOp::Clear(sky), wgpu::LoadOp::Clear(1.0))
        }
        PassKind::OnBackdrop => (wgpu::LoadOp::Load, wgpu::LoadOp::Load),
        PassKind::OnBackdropColour => (wgpu::LoadOp::Load, wgpu::LoadOp::Clear(1.0)),
    };
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(if kind == PassKind::Backdrop {
            "backdrop"
        } else {
            "frame"
        }),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target,
            ops: wgpu::Operations {
                load: colour_load,
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: depth_load,
                // The backdrop's depth is kept; a frame's is not needed after its pass.
                store: if kind == PassKind::Backdrop {
                    wgpu::StoreOp::Store
                } else {
                    wgpu::StoreOp::Discard
                },
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}

/// Whether a sphere can show in the view of `view_proj` (planes taken from the matrix rows).
pub(super) fn sphere_visible(view_proj: &Mat4, centre: Vector, radius: f32) -> bool {
    let m = view_proj.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    // Left, right, bottom, top, near (z ≥ 0), far.
    let planes = [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2];
    let p = centre.extend(1.0);
    planes.iter().all(|plane| {
        let length = plane.truncate().length().max(1e-12);
        plane.dot(p) / length >= -radius
    })
}

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct CameraUniform {
    pub(super) view_proj: [[f32; 4]; 4],
    pub(super) light: [f32; 4],
    pub(super) grid: [f32; 4],
    /// xy: where the ground grid's lines cross (the map's lower-left corner, m).
    pub(super) grid_origin: [f32; 4],
    /// xyz: where the camera is (m).
    pub(super) eye: [f32; 4],
}

pub(super) fn vertex_buffer(
    device: &wgpu::Device,
    label: &str,
    vertices: &[Vertex],
) -> wgpu::Buffer {
    let placeholder = [Vertex {
        position: [0.0; 3],
        normal: [0.0; 3],
        colour: [0.0; 4],
    }; 3];
    let contents: &[Vertex] = if vertices.is_empty() {
        &placeholder
    } else {
        vertices
    };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(contents),
        usage: wgpu::BufferUsages::VERTEX,
    })
}

/// A run's trace ribbon as far as it has grown by `t_s`.
pub(super) fn draw_ribbon(pass: &mut wgpu::RenderPass<'_>, ribbon: &TraceRibbon, t_s: f64) {
    let vertices = ribbon.vertices_at(t_s);
    if vertices > 0 {
        pass.set_vertex_buffer(0, ribbon.buffer.slice(..));
        pass.draw(0..vertices, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::top_down;

    #[test]
    fn culling_keeps_what_the_camera_sees() {
        let m = top_down([0.0, 0.0], [30.0, 30.0], 1.0);
        assert!(sphere_visible(&m, Vector::new(15.0, 15.0, 0.0), 0.5));
        assert!(
            sphere_visible(&m, Vector::new(30.3, 15.0, 0.0), 0.5),
            "overlapping the edge"
        );
        assert!(!sphere_visible(&m, Vector::new(40.0, 15.0, 0.0), 0.5));
    }
}
