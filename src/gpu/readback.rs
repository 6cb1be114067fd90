//! Reading GPU data back to the CPU (tests, PNG output).

use super::GpuContext;

#[derive(Debug, thiserror::Error)]
pub enum ReadbackError {
    #[error("mapping the readback buffer failed: {0}")]
    Map(String),
    #[error(transparent)]
    Gpu(#[from] super::GpuError),
}

/// Copies an RGBA8 (or BGRA8) texture into tightly packed rows. Rows are copied through a buffer
/// with rows padded to `COPY_BYTES_PER_ROW_ALIGNMENT` (256 bytes), then unpadded here.
pub fn read_texture_rgba8(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
) -> Result<Vec<u8>, ReadbackError> {
    let (width, height) = (texture.width(), texture.height());
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("texture readback"),
        size: (padded * height) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        texture.size(),
    );
    ctx.queue.submit([encoder.finish()]);
    let bytes = map_read(ctx, &buffer)?;
    let mut out = Vec::with_capacity((unpadded * height) as usize);
    for row in bytes.chunks_exact(padded as usize) {
        out.extend_from_slice(&row[..unpadded as usize]);
    }
    Ok(out)
}

/// Copies `size` bytes of `src` (which needs `COPY_SRC`) back to the CPU.
pub fn read_buffer(
    ctx: &GpuContext,
    src: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>, ReadbackError> {
    Ok(read_buffers(ctx, &[(src, size)])?.remove(0))
}

/// Copies the first `size` bytes of each buffer back with one submission and one wait.
/// Sizes must be multiples of 4.
pub fn read_buffers(
    ctx: &GpuContext,
    sources: &[(&wgpu::Buffer, u64)],
) -> Result<Vec<Vec<u8>>, ReadbackError> {
    let total: u64 = sources.iter().map(|(_, s)| *s).sum();
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("buffer readback"),
        size: total.max(4),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    let mut offset = 0;
    for (src, size) in sources {
        encoder.copy_buffer_to_buffer(src, 0, &staging, offset, *size);
        offset += size;
    }
    ctx.queue.submit([encoder.finish()]);
    let bytes = map_read(ctx, &staging)?;
    let mut out = Vec::with_capacity(sources.len());
    let mut offset = 0usize;
    for (_, size) in sources {
        out.push(bytes[offset..offset + *size as usize].to_vec());
        offset += *size as usize;
    }
    Ok(out)
}

fn map_read(ctx: &GpuContext, buffer: &wgpu::Buffer) -> Result<Vec<u8>, ReadbackError> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, .., move |r| {
        let _ = tx.send(r);
    });
    ctx.wait_idle()?;
    rx.recv()
        .map_err(|e| ReadbackError::Map(e.to_string()))?
        .map_err(|e| ReadbackError::Map(e.to_string()))?;
    let data = buffer
        .get_mapped_range(..)
        .map_err(|e| ReadbackError::Map(e.to_string()))?
        .to_vec();
    buffer.unmap();
    Ok(data)
}

/// A readback that never waits: the copy is recorded into the frame's own encoder, mapping
/// starts after that frame is submitted, and the bytes are taken in a later frame once the GPU
/// got there. One read is in flight at a time; `encode` says no while one is.
pub struct AsyncReadback {
    staging: wgpu::Buffer,
    phase: ReadPhase,
    done: std::sync::Arc<std::sync::Mutex<Option<Result<(), wgpu::BufferAsyncError>>>>,
    /// Row layout of a texture copy (padded and unpadded bytes per row), none for buffers.
    rows: Option<(u32, u32)>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ReadPhase {
    Idle,
    Copied,
    Mapping,
}

impl AsyncReadback {
    /// Room for `size` bytes of buffer copies.
    pub fn for_buffers(ctx: &GpuContext, label: &str, size: u64) -> Self {
        Self::new(ctx, label, size.max(4), None)
    }

    /// Room for one RGBA8 texture of `width`×`height` (rows padded for the copy).
    pub fn for_texture(ctx: &GpuContext, width: u32, height: u32) -> Self {
        let unpadded = width * 4;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded = unpadded.div_ceil(align) * align;
        Self::new(
            ctx,
            "frame grab",
            padded as u64 * height as u64,
            Some((padded, unpadded)),
        )
    }

    fn new(ctx: &GpuContext, label: &str, size: u64, rows: Option<(u32, u32)>) -> Self {
        Self {
            staging: ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            }),
            phase: ReadPhase::Idle,
            done: Default::default(),
            rows,
        }
    }

    /// Whether no read is in flight.
    pub fn is_idle(&self) -> bool {
        self.phase == ReadPhase::Idle
    }

    /// Records copies of `sources` (concatenated) unless a read is in flight.
    pub fn encode_buffers(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        sources: &[(&wgpu::Buffer, u64)],
    ) -> bool {
        if !self.is_idle() {
            return false;
        }
        let mut offset = 0;
        for (src, size) in sources {
            encoder.copy_buffer_to_buffer(src, 0, &self.staging, offset, *size);
            offset += size;
        }
        self.phase = ReadPhase::Copied;
        true
    }

    /// Records a copy of `texture` unless a read is in flight (or its size differs).
    pub fn encode_texture(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
    ) -> bool {
        let Some((padded, _)) = self.rows else {
            return false;
        };
        if !self.is_idle() || padded as u64 * texture.height() as u64 != self.staging.size() {
            return false;
        }
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &self.staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(texture.height()),
                },
            },
            texture.size(),
        );
        self.phase = ReadPhase::Copied;
        true
    }

    /// Call after submitting the encoder that holds the copy: starts mapping.
    pub fn submitted(&mut self) {
        if self.phase != ReadPhase::Copied {
            return;
        }
        let done = self.done.clone();
        *done.lock().unwrap_or_else(|p| p.into_inner()) = None;
        self.staging.map_async(wgpu::MapMode::Read, .., move |r| {
            *done.lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
        });
        self.phase = ReadPhase::Mapping;
    }

    /// The bytes of the read in flight once the GPU has written them (texture rows unpadded);
    /// `None` while it has not. Never waits.
    pub fn try_take(&mut self, ctx: &GpuContext) -> Option<Result<Vec<u8>, ReadbackError>> {
        if self.phase != ReadPhase::Mapping {
            return None;
        }
        let _ = ctx.device.poll(wgpu::PollType::Poll);
        let result = self.done.lock().unwrap_or_else(|p| p.into_inner()).take()?;
        self.phase = ReadPhase::Idle;
        if let Err(e) = result {
            return Some(Err(ReadbackError::Map(e.to_string())));
        }
        let bytes = match self.staging.get_mapped_range(..) {
            Ok(view) => match self.rows {
                Some((padded, unpadded)) => view
                    .chunks_exact(padded as usize)
                    .flat_map(|row| &row[..unpadded as usize])
                    .copied()
                    .collect(),
                None => view.to_vec(),
            },
            Err(e) => return Some(Err(ReadbackError::Map(e.to_string()))),
        };
        self.staging.unmap();
        Some(Ok(bytes))
    }

    /// Waits for the read in flight (shutdown, a last frame that must not be lost).
    pub fn wait(&mut self, ctx: &GpuContext) -> Option<Result<Vec<u8>, ReadbackError>> {
        if self.phase == ReadPhase::Copied {
            self.submitted();
        }
        if self.phase != ReadPhase::Mapping {
            return None;
        }
        if let Err(e) = ctx.wait_idle() {
            return Some(Err(e.into()));
        }
        self.try_take(ctx)
    }
}
