//! One small timing API for every pass: GPU timestamp queries where the adapter has them,
//! otherwise nothing per pass (callers still measure whole frames on the CPU).
//!
//! Use: `begin_frame`, pass `render_pass_writes("name")` into each pass descriptor,
//! `resolve(&mut encoder)` before finishing the encoder, then after submission `read(ctx)`.

use super::GpuContext;

/// Time one pass took on the GPU.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PassTiming {
    pub pass: &'static str,
    pub ms: f64,
}

pub struct GpuTimer {
    queries: Option<Queries>,
    labels: Vec<&'static str>,
}

struct Queries {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    capacity: u32,
    period_ns: f64,
}

impl GpuTimer {
    /// Room for `max_passes` passes per frame.
    pub fn new(ctx: &GpuContext, max_passes: u32) -> Self {
        let queries = ctx
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
            .then(|| {
                let capacity = 2 * max_passes;
                Queries {
                    set: ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
                        label: Some("pass timestamps"),
                        ty: wgpu::QueryType::Timestamp,
                        count: capacity,
                    }),
                    resolve: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("timestamp resolve"),
                        size: capacity as u64 * 8,
                        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                        mapped_at_creation: false,
                    }),
                    capacity,
                    period_ns: ctx.queue.get_timestamp_period() as f64,
                }
            });
        Self {
            queries,
            labels: Vec::new(),
        }
    }

    /// Whether per-pass GPU times are measured.
    pub fn supported(&self) -> bool {
        self.queries.is_some()
    }

    pub fn begin_frame(&mut self) {
        self.labels.clear();
    }

    fn next_pair(&mut self, label: &'static str) -> Option<(&wgpu::QuerySet, u32)> {
        let q = self.queries.as_ref()?;
        let index = 2 * self.labels.len() as u32;
        if index + 2 > q.capacity {
            return None;
        }
        self.labels.push(label);
        Some((&q.set, index))
    }

    /// Timestamp writes for a render pass, or `None` without support.
    pub fn render_pass_writes(
        &mut self,
        label: &'static str,
    ) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.next_pair(label)
            .map(|(set, i)| wgpu::RenderPassTimestampWrites {
                query_set: set,
                beginning_of_pass_write_index: Some(i),
                end_of_pass_write_index: Some(i + 1),
            })
    }

    /// Timestamp writes for a compute pass, or `None` without support.
    pub fn compute_pass_writes(
        &mut self,
        label: &'static str,
    ) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        self.next_pair(label)
            .map(|(set, i)| wgpu::ComputePassTimestampWrites {
                query_set: set,
                beginning_of_pass_write_index: Some(i),
                end_of_pass_write_index: Some(i + 1),
            })
    }

    /// Resolves this frame's queries; call before finishing the encoder.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        if let Some(q) = &self.queries {
            let n = 2 * self.labels.len() as u32;
            if n > 0 {
                encoder.resolve_query_set(&q.set, 0..n, &q.resolve, 0);
            }
        }
    }

    /// The resolved timestamps of this frame and its pass labels, for an asynchronous readback
    /// (decode the bytes with [`Self::decode`]); none without support or passes.
    pub fn resolve_source(&self) -> Option<(&wgpu::Buffer, u64, Vec<&'static str>)> {
        let q = self.queries.as_ref()?;
        let n = 2 * self.labels.len() as u64;
        (n > 0).then(|| (&q.resolve, n * 8, self.labels.clone()))
    }

    /// Pass times from resolved timestamps read back for `labels`.
    pub fn decode(&self, labels: &[&'static str], bytes: &[u8]) -> Vec<PassTiming> {
        let Some(q) = &self.queries else {
            return Vec::new();
        };
        let stamps: &[u64] = bytemuck::cast_slice(bytes);
        labels
            .iter()
            .enumerate()
            .filter(|(i, _)| 2 * i + 1 < stamps.len())
            .map(|(i, &pass)| PassTiming {
                pass,
                ms: stamps[2 * i + 1].saturating_sub(stamps[2 * i]) as f64 * q.period_ns * 1e-6,
            })
            .collect()
    }

    /// Reads the resolved times (blocks until the GPU is done). Empty without support.
    pub fn read(&self, ctx: &GpuContext) -> Vec<PassTiming> {
        let Some(q) = &self.queries else {
            return Vec::new();
        };
        let n = 2 * self.labels.len() as u64;
        if n == 0 {
            return Vec::new();
        }
        let Ok(bytes) = super::read_buffer(ctx, &q.resolve, n * 8) else {
            return Vec::new();
        };
        let stamps: &[u64] = bytemuck::cast_slice(&bytes);
        self.labels
            .iter()
            .enumerate()
            .map(|(i, &pass)| PassTiming {
                pass,
                ms: stamps[2 * i + 1].saturating_sub(stamps[2 * i]) as f64 * q.period_ns * 1e-6,
            })
            .collect()
    }
}
