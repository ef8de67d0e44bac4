//! The GPU side of a frame: the scene shader's pipelines, the frame's targets (colour, depth,
//! multisampling, the map backdrop, the read-back buffer) and the scene pass.

use rapier3d::glamx::glam::Mat4;
use rapier3d::math::Vector;
use wgpu::util::DeviceExt;

use super::geometry::{self, Vertex, palette};
use super::scene::TraceRibbon;
use super::*;

pub(super) const SHADER: &str = include_str!("../../shaders/scene.wgsl");
pub(super) const UNIFORM_STRIDE: u64 = 256;
/// What is made once per device: the shader, the pipeline and the per-panel camera uniforms.
pub(super) struct ScenePipeline {
    /// For what is drawn in order: a fragment passes where it is as near as what is there.
    pub(super) pipeline: wgpu::RenderPipeline,
    /// For drawing front to back: what is drawn in the reverse of the order it stands for,
    /// a fragment passing only where it is strictly nearer. That keeps what is seen (the
    /// nearest, and at a tie the later in the original order), while the ground, drawn last,
    /// is not shaded where walls, mud, the path or a trace cover it.
    pub(super) reversed_pipeline: wgpu::RenderPipeline,
    /// The same with back faces culled, for the worlds: closed, outward-wound shapes whose
    /// triangles are stored in reverse order (see [`reverse_triangles`]).
    pub(super) world_pipeline: wgpu::RenderPipeline,
    pub(super) camera_buffer: wgpu::Buffer,
    pub(super) camera_bind_group: wgpu::BindGroup,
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
        let pipeline = |cull_mode, depth_compare| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("scene"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertex_layout.clone())],
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOUR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(depth_compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: samples,
                    ..Default::default()
                },
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::CompareFunction::{Less, LessEqual};
        let back = Some(wgpu::Face::Back);
        let reversed_pipeline = pipeline(None, Less);
        let world_pipeline = pipeline(back, Less);
        let pipeline = pipeline(None, LessEqual);

        let camera_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("cameras"),
            size: UNIFORM_STRIDE * panels.max(1) as u64,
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
    let (colour_load, depth_load) = if kind != PassKind::OnBackdrop {
        let sky = wgpu::Color {
            r: f64::from(sky[0]),
            g: f64::from(sky[1]),
            b: f64::from(sky[2]),
            a: 1.0,
        };
        (wgpu::LoadOp::Clear(sky), wgpu::LoadOp::Clear(1.0))
    } else {
        (wgpu::LoadOp::Load, wgpu::LoadOp::Load)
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
    let pieces = ribbon.piece_end_s.partition_point(|&end| end <= t_s) as u32;
    if pieces > 0 {
        pass.set_vertex_buffer(0, ribbon.buffer.slice(..));
        pass.draw(0..pieces * 6, 0..1);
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
