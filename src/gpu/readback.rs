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
