//! Copy a texture or a buffer back to the CPU.

use super::{GpuContext, GpuError};

/// Bytes per texel of the formats dermis reads back.
fn texel_size(format: wgpu::TextureFormat) -> Result<u32, GpuError> {
    format
        .block_copy_size(Some(wgpu::TextureAspect::All))
        .or_else(|| format.block_copy_size(Some(wgpu::TextureAspect::DepthOnly)))
        .ok_or_else(|| GpuError::Readback(format!("cannot read back format {format:?}")))
}

/// Read mip 0, layer 0 of `texture` into a tightly packed byte vector.
pub fn read_texture_bytes(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<Vec<u8>, GpuError> {
    read_layer_bytes(ctx, texture, 0)
}

/// Read mip 0, array layer `layer` of `texture` into a tightly packed byte vector (a depth
/// format's depth aspect: Depth32Float as f32).
pub fn read_layer_bytes(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
    layer: u32,
) -> Result<Vec<u8>, GpuError> {
    let (w, h) = (texture.width(), texture.height());
    let bpp = texel_size(texture.format())?;
    let unpadded = w * bpp;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let padded = unpadded.div_ceil(align) * align;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: (padded * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    if !texture.usage().contains(wgpu::TextureUsages::COPY_SRC) {
        return Err(GpuError::Readback(format!(
            "texture of format {:?} was not made with COPY_SRC",
            texture.format()
        )));
    }
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d {
                x: 0,
                y: 0,
                z: layer,
            },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    let commands = ctx.checked("reading a texture back", || enc.finish())?;
    ctx.queue.submit([commands]);
    let view = map_read(ctx, &buffer)?;
    let mut out = Vec::with_capacity((unpadded * h) as usize);
    for row in 0..h {
        let start = (row * padded) as usize;
        out.extend_from_slice(&view[start..start + unpadded as usize]);
    }
    drop(view);
    buffer.unmap();
    Ok(out)
}

/// Wait for the queue and map `buffer` (MAP_READ) whole.
fn map_read(ctx: &GpuContext, buffer: &wgpu::Buffer) -> Result<wgpu::BufferView, GpuError> {
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.wait_idle()?;
    rx.recv()
        .map_err(|e| GpuError::Readback(e.to_string()))?
        .map_err(|e| GpuError::Readback(e.to_string()))?;
    slice
        .get_mapped_range()
        .map_err(|e| GpuError::Readback(format!("{e:?}")))
}

/// Read a whole buffer (made with COPY_SRC) back.
pub fn read_buffer(ctx: &GpuContext, source: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    if !source.usage().contains(wgpu::BufferUsages::COPY_SRC) {
        return Err(GpuError::Readback(
            "buffer was not made with COPY_SRC".into(),
        ));
    }
    let size = source.size();
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(source, 0, &buffer, 0, size);
    let commands = ctx.checked("reading a buffer back", || enc.finish())?;
    ctx.queue.submit([commands]);
    let out = map_read(ctx, &buffer)?.to_vec();
    buffer.unmap();
    Ok(out)
}

/// Read an 8-bit RGBA texture (Rgba8Unorm or Rgba8UnormSrgb) as bytes.
pub fn read_texture_rgba8(ctx: &GpuContext, texture: &wgpu::Texture) -> Result<Vec<u8>, GpuError> {
    read_texture_bytes(ctx, texture)
}

/// Read a float texture (R32Float, Rg32Float, Rgba32Float or Rgba16Float) as f32 values,
/// `channels` per texel.
pub fn read_texture_f32(
    ctx: &GpuContext,
    texture: &wgpu::Texture,
) -> Result<(Vec<f32>, u32), GpuError> {
    let bytes = read_texture_bytes(ctx, texture)?;
    use wgpu::TextureFormat as F;
    Ok(match texture.format() {
        F::R32Float => (bytemuck::pod_collect_to_vec(&bytes), 1),
        F::Rg32Float => (bytemuck::pod_collect_to_vec(&bytes), 2),
        F::Rgba32Float => (bytemuck::pod_collect_to_vec(&bytes), 4),
        F::Rgba16Float => {
            let halves: Vec<u16> = bytemuck::pod_collect_to_vec(&bytes);
            (halves.into_iter().map(f16_to_f32).collect(), 4)
        }
        f => {
            return Err(GpuError::Readback(format!(
                "cannot read back {f:?} as floats"
            )));
        }
    })
}

/// IEEE half to single precision.
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = ((h >> 15) & 1) as u32;
    let exp = ((h >> 10) & 0x1f) as u32;
    let frac = (h & 0x3ff) as u32;
    let bits = if exp == 0 {
        if frac == 0 {
            sign << 31
        } else {
            // subnormal: normalise
            let mut e = 127 - 15 + 1;
            let mut f = frac;
            while f & 0x400 == 0 {
                f <<= 1;
                e -= 1;
            }
            (sign << 31) | ((e as u32) << 23) | ((f & 0x3ff) << 13)
        }
    } else if exp == 31 {
        (sign << 31) | (0xff << 23) | (frac << 13)
    } else {
        (sign << 31) | ((exp + 127 - 15) << 23) | (frac << 13)
    };
    f32::from_bits(bits)
}
