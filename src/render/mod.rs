//! The wgpu pipelines that draw a view: the video frame (`shaders/video.wgsl`) and the
//! overlay of anti-aliased lines, discs and rings (`shaders/overlay.wgsl`) whose widths are
//! in screen pixels, so they keep their size at any zoom. The same [`ViewRenderer`] draws
//! inside the window (through an egui paint callback) and offscreen ([`offscreen`]) for the
//! snapshot tests and the overlay video.
//!
//! Coordinates: a view shows an "image" (the video frame, or the 3D view's virtual image)
//! placed in its viewport by a [`ViewTransform`]: `viewport_px = image_px · scale + offset`.

pub mod offscreen;
pub mod primitive;

use glam::Vec2;
use std::collections::HashMap;
use std::sync::Arc;

use eframe::wgpu;

use crate::image::RgbaFrame;

pub use primitive::{Primitive, Shape};

/// Image pixels → viewport pixels: `(x · scale · pixel_aspect, y · scale) + offset`. The
/// pixel aspect (width / height of a stored pixel, the video's sample aspect ratio) shows a
/// non-square-pixel frame (SD broadcast) at its true shape; clicks map back to stored pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewTransform {
    pub scale: f32,
    pub offset: [f32; 2],
    pub pixel_aspect: f32,
}

impl ViewTransform {
    /// Image pixels are viewport pixels.
    pub fn identity() -> ViewTransform {
        ViewTransform {
            scale: 1.0,
            offset: [0.0, 0.0],
            pixel_aspect: 1.0,
        }
    }

    /// The whole image (of square pixels), centred and as large as fits in the viewport.
    pub fn fit(image_px: [f32; 2], viewport_px: [f32; 2]) -> ViewTransform {
        ViewTransform::fit_with_aspect(image_px, 1.0, viewport_px)
    }

    /// The whole image of pixels `pixel_aspect` times as wide as high, centred and as large
    /// as fits in the viewport.
    pub fn fit_with_aspect(
        image_px: [f32; 2],
        pixel_aspect: f32,
        viewport_px: [f32; 2],
    ) -> ViewTransform {
        let pixel_aspect = if pixel_aspect.is_finite() && pixel_aspect > 0.0 {
            pixel_aspect
        } else {
            1.0
        };
        let shown_width = image_px[0] * pixel_aspect;
        let scale = (viewport_px[0] / shown_width.max(1.0))
            .min(viewport_px[1] / image_px[1].max(1.0))
            .max(1e-6);
        ViewTransform {
            scale,
            offset: [
                0.5 * (viewport_px[0] - shown_width * scale),
                0.5 * (viewport_px[1] - image_px[1] * scale),
            ],
            pixel_aspect,
        }
    }

    /// The scale of image x and of image y.
    pub fn scales(&self) -> [f32; 2] {
        [self.scale * self.pixel_aspect, self.scale]
    }

    pub fn image_to_viewport(&self, p: [f32; 2]) -> [f32; 2] {
        (Vec2::from(p) * Vec2::from(self.scales()) + Vec2::from(self.offset)).into()
    }

    pub fn viewport_to_image(&self, p: [f32; 2]) -> [f32; 2] {
        ((Vec2::from(p) - Vec2::from(self.offset)) / Vec2::from(self.scales())).into()
    }

    /// Zooms by `factor` keeping the image point under `viewport_point` in place.
    pub fn zoomed_about(&self, viewport_point: [f32; 2], factor: f32) -> ViewTransform {
        let fixed = self.viewport_to_image(viewport_point);
        let zoomed = ViewTransform {
            scale: (self.scale * factor).clamp(1e-3, 1e3),
            ..*self
        };
        let [sx, sy] = zoomed.scales();
        ViewTransform {
            offset: [
                viewport_point[0] - fixed[0] * sx,
                viewport_point[1] - fixed[1] * sy,
            ],
            ..zoomed
        }
    }

    /// The same transform in physical pixels (egui points × `pixels_per_point`).
    pub fn scaled(&self, pixels_per_point: f32) -> ViewTransform {
        ViewTransform {
            scale: self.scale * pixels_per_point,
            offset: [
                self.offset[0] * pixels_per_point,
                self.offset[1] * pixels_per_point,
            ],
            pixel_aspect: self.pixel_aspect,
        }
    }
}

/// Everything one view shows in one frame.
#[derive(Debug, Clone)]
pub struct ViewScene {
    /// Size of the viewport in physical pixels.
    pub viewport_px: [f32; 2],
    /// Image pixels → physical viewport pixels.
    pub transform: ViewTransform,
    /// Size of the image in pixels.
    pub image_px: [f32; 2],
    /// The frame to show under the overlay, with a key that changes when the image does.
    pub frame: Option<(u64, Arc<RgbaFrame>)>,
    /// Background where there is no frame (RGBA 0..1).
    pub background: [f32; 4],
    /// The overlay, in image pixels (widths in viewport pixels).
    pub primitives: Vec<Primitive>,
}

struct FrameGpu {
    key: u64,
    size: (u32, u32),
    texture: wgpu::Texture,
    bind_group: wgpu::BindGroup,
}

struct ViewGpu {
    uniform: wgpu::Buffer,
    uniform_group: wgpu::BindGroup,
    frame: Option<FrameGpu>,
    show_frame: bool,
    instances: wgpu::Buffer,
    capacity: usize,
    count: u32,
}

/// The pipelines and the per-view buffers.
pub struct ViewRenderer {
    video_pipeline: wgpu::RenderPipeline,
    overlay_pipeline: wgpu::RenderPipeline,
    view_layout: wgpu::BindGroupLayout,
    frame_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    views: HashMap<u64, ViewGpu>,
}

impl std::fmt::Debug for ViewRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ViewRenderer")
            .field("views", &self.views.len())
            .finish_non_exhaustive()
    }
}

const UNIFORM_BYTES: u64 = 32;
const INSTANCE_BYTES: u64 = (primitive::INSTANCE_FLOATS * 4) as u64;

impl ViewRenderer {
    /// Builds the pipelines for a colour target of `format`.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> ViewRenderer {
        let view_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("view uniforms"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("video frame"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let video_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("video.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/video.wgsl").into()),
        });
        let overlay_shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("overlay.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/overlay.wgsl").into()),
        });
        let video_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("video"),
            bind_group_layouts: &[Some(&view_layout), Some(&frame_layout)],
            immediate_size: 0,
        });
        let overlay_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("overlay"),
            bind_group_layouts: &[Some(&view_layout)],
            immediate_size: 0,
        });
        let video_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("video"),
            layout: Some(&video_layout),
            vertex: wgpu::VertexState {
                module: &video_shader,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &video_shader,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let attributes = wgpu::vertex_attr_array![
            0 => Float32x2, 1 => Float32x2, 2 => Float32x4, 3 => Float32, 4 => Float32
        ];
        let overlay_pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("overlay"),
            layout: Some(&overlay_layout),
            vertex: wgpu::VertexState {
                module: &overlay_shader,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: INSTANCE_BYTES,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &overlay_shader,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("video frame"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        ViewRenderer {
            video_pipeline,
            overlay_pipeline,
            view_layout,
            frame_layout,
            sampler,
            views: HashMap::new(),
        }
    }

    /// Uploads what view `view_id` shows: uniforms, the frame (only when its key changed)
    /// and the overlay instances.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        view_id: u64,
        scene: &ViewScene,
    ) {
        let view_layout = &self.view_layout;
        let view = self.views.entry(view_id).or_insert_with(|| {
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("view uniforms"),
                size: UNIFORM_BYTES,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let uniform_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("view uniforms"),
                layout: view_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                }],
            });
            let capacity = 256;
            let instances = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("overlay instances"),
                size: capacity as u64 * INSTANCE_BYTES,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            ViewGpu {
                uniform,
                uniform_group,
                frame: None,
                show_frame: false,
                instances,
                capacity,
                count: 0,
            }
        });
        let [scale_x, scale_y] = scene.transform.scales();
        let uniforms: [f32; 8] = [
            scale_x,
            scale_y,
            scene.transform.offset[0],
            scene.transform.offset[1],
            scene.viewport_px[0].max(1.0),
            scene.viewport_px[1].max(1.0),
            scene.image_px[0],
            scene.image_px[1],
        ];
        queue.write_buffer(&view.uniform, 0, bytemuck::cast_slice(&uniforms));

        view.show_frame = false;
        if let Some((key, frame)) = &scene.frame
            && frame.width > 0
            && frame.height > 0
            && frame.pixels.len() == 4 * frame.width as usize * frame.height as usize
        {
            let size = (frame.width, frame.height);
            let reuse = view.frame.as_ref().is_some_and(|f| f.size == size);
            if !reuse {
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("video frame"),
                    size: wgpu::Extent3d {
                        width: size.0,
                        height: size.1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                let texture_view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("video frame"),
                    layout: &self.frame_layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::TextureView(&texture_view),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::Sampler(&self.sampler),
                        },
                    ],
                });
                view.frame = Some(FrameGpu {
                    key: u64::MAX,
                    size,
                    texture,
                    bind_group,
                });
            }
            if let Some(gpu) = &mut view.frame {
                if gpu.key != *key {
                    queue.write_texture(
                        gpu.texture.as_image_copy(),
                        &frame.pixels,
                        wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(4 * size.0),
                            rows_per_image: Some(size.1),
                        },
                        wgpu::Extent3d {
                            width: size.0,
                            height: size.1,
                            depth_or_array_layers: 1,
                        },
                    );
                    gpu.key = *key;
                }
                view.show_frame = true;
            }
        }

        let data = primitive::instance_data(&scene.primitives);
        let needed = scene.primitives.len();
        if needed > view.capacity {
            view.capacity = needed.next_power_of_two();
            view.instances = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("overlay instances"),
                size: view.capacity as u64 * INSTANCE_BYTES,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        if needed > 0 {
            queue.write_buffer(&view.instances, 0, bytemuck::cast_slice(&data));
        }
        view.count = needed as u32;
    }

    /// Draws view `view_id` as last prepared (nothing if it never was).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>, view_id: u64) {
        let Some(view) = self.views.get(&view_id) else {
            return;
        };
        if view.show_frame
            && let Some(frame) = &view.frame
        {
            pass.set_pipeline(&self.video_pipeline);
            pass.set_bind_group(0, &view.uniform_group, &[]);
            pass.set_bind_group(1, &frame.bind_group, &[]);
            pass.draw(0..6, 0..1);
        }
        if view.count > 0 {
            pass.set_pipeline(&self.overlay_pipeline);
            pass.set_bind_group(0, &view.uniform_group, &[]);
            pass.set_vertex_buffer(0, view.instances.slice(..));
            pass.draw(0..6, 0..view.count);
        }
    }
}

#[cfg(test)]
mod view_transform_tests {
    use super::ViewTransform;

    #[test]
    fn non_square_pixels_are_shown_at_their_shape_and_clicks_map_back() {
        // 720 × 576 stored for 16:9: shown 1024 × 576.
        let t = ViewTransform::fit_with_aspect([720.0, 576.0], 64.0 / 45.0, [1024.0, 576.0]);
        let right_bottom = t.image_to_viewport([720.0, 576.0]);
        assert!((right_bottom[0] - 1024.0).abs() < 1e-3 && (right_bottom[1] - 576.0).abs() < 1e-3);
        let zoomed = t.zoomed_about([300.0, 200.0], 2.5);
        let fixed = t.viewport_to_image([300.0, 200.0]);
        let again = zoomed.viewport_to_image([300.0, 200.0]);
        assert!((fixed[0] - again[0]).abs() < 1e-3 && (fixed[1] - again[1]).abs() < 1e-3);
        let back = zoomed.viewport_to_image(zoomed.image_to_viewport([123.0, 456.0]));
        assert!((back[0] - 123.0).abs() < 1e-3 && (back[1] - 456.0).abs() < 1e-3);
        assert_eq!(zoomed.scaled(2.0).pixel_aspect, t.pixel_aspect);
    }
}
