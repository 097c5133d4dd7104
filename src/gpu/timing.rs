//! Per-pass GPU time from timestamp queries written at the beginning and end of each pass.
//!
//! The timer is built once with room for a fixed number of passes; each frame the renderer asks
//! for the timestamp writes of a named pass, and after the frame the resolved times are read back.

use super::{GpuContext, GpuError};

/// Timestamp queries for up to a fixed number of passes a frame, and their read-back. Passes past
/// the capacity, and every pass on a device without timestamps, go untimed.
pub struct PassTimer {
    query_set: Option<wgpu::QuerySet>,
    resolve: Option<wgpu::Buffer>,
    readback: Option<wgpu::Buffer>,
    capacity: u32,
    names: Vec<&'static str>,
    period_ns: f32,
    /// Passes made of steps time each step as its own pass (the Gaussian chain's blurs).
    steps: bool,
    /// Whether timestamps can be written between the dispatches of one compute pass
    /// (`TIMESTAMP_QUERY_INSIDE_PASSES`): then a frame's compute work stays in one pass, its
    /// parts timed by timestamps written between them (render::recorder).
    inside_passes: bool,
}

impl PassTimer {
    /// A timer for up to `capacity` passes a frame; inert where the device has no timestamps.
    pub fn new(ctx: &GpuContext, capacity: u32) -> Self {
        if !ctx.timestamps {
            return Self::disabled();
        }
        let count = capacity * 2;
        let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        let size = count as u64 * 8;
        let resolve = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp readback"),
            size,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            query_set: Some(query_set),
            resolve: Some(resolve),
            readback: Some(readback),
            capacity,
            names: Vec::with_capacity(capacity as usize),
            period_ns: ctx.queue.get_timestamp_period(),
            steps: false,
            inside_passes: ctx
                .device
                .features()
                .contains(wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES),
        }
    }

    /// A timer that times nothing: every `*_writes` is `None`, every read empty.
    pub fn disabled() -> Self {
        Self {
            query_set: None,
            resolve: None,
            readback: None,
            capacity: 0,
            names: Vec::new(),
            period_ns: 0.0,
            steps: false,
            inside_passes: false,
        }
    }

    /// Time the steps of passes made of steps (the Gaussian chain's blurs) each as its own pass
    /// (`dermis bench` with `DERMIS_TIME_STEPS=1`); a pass per step costs a little itself.
    pub fn time_steps(&mut self, on: bool) {
        self.steps = on;
    }

    /// Whether the steps are timed apart ([`Self::time_steps`]), on a device with timestamps.
    pub fn times_steps(&self) -> bool {
        self.steps && self.enabled()
    }

    /// Whether timestamps are written (the device has them).
    pub fn enabled(&self) -> bool {
        self.query_set.is_some()
    }

    /// Forget last frame's passes.
    pub fn begin_frame(&mut self) {
        self.names.clear();
    }

    /// The query set the timestamps are written into (`None` when disabled).
    pub fn query_set(&self) -> Option<&wgpu::QuerySet> {
        self.query_set.as_ref()
    }

    /// Whether this timer writes timestamps inside compute passes (enabled, and the device can).
    pub fn inside_passes(&self) -> bool {
        self.inside_passes && self.enabled()
    }

    /// The query set and the first of the two query indices (begin, end) for a part of a frame
    /// named `name`; `None` when disabled or the frame's capacity is used up.
    pub fn slot(&mut self, name: &'static str) -> Option<(&wgpu::QuerySet, u32)> {
        let qs = self.query_set.as_ref()?;
        if self.names.len() as u32 >= self.capacity {
            return None;
        }
        let i = self.names.len() as u32;
        self.names.push(name);
        Some((qs, i * 2))
    }

    /// The timestamp writes for compute pass `name`, to put in its descriptor; `None` when
    /// disabled or the frame's capacity is used up.
    pub fn compute_writes(
        &mut self,
        name: &'static str,
    ) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        self.slot(name)
            .map(|(query_set, i)| wgpu::ComputePassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(i),
                end_of_pass_write_index: Some(i + 1),
            })
    }

    /// The timestamp writes for render pass `name`, as [`PassTimer::compute_writes`].
    pub fn render_writes(
        &mut self,
        name: &'static str,
    ) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.slot(name)
            .map(|(query_set, i)| wgpu::RenderPassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: Some(i),
                end_of_pass_write_index: Some(i + 1),
            })
    }

    /// Record the resolve of this frame's queries; call once at the end of the frame's encoder.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        if let (Some(qs), Some(res), Some(rb)) = (&self.query_set, &self.resolve, &self.readback) {
            let n = self.names.len() as u32 * 2;
            if n == 0 {
                return;
            }
            encoder.resolve_query_set(qs, 0..n, res, 0);
            encoder.copy_buffer_to_buffer(res, 0, rb, 0, n as u64 * 8);
        }
    }

    /// After the frame was submitted: wait and return (pass name, milliseconds) in frame order.
    pub fn read(&self, ctx: &GpuContext) -> Result<Vec<(&'static str, f64)>, GpuError> {
        Ok(self.read_frame(ctx)?.0)
    }

    /// As [`PassTimer::read`], and the span from the first pass's start to the last pass's end
    /// (the frame's GPU time, gaps between passes included), in milliseconds.
    pub fn read_frame(
        &self,
        ctx: &GpuContext,
    ) -> Result<(Vec<(&'static str, f64)>, f64), GpuError> {
        let Some(rb) = &self.readback else {
            return Ok((Vec::new(), 0.0));
        };
        let n = self.names.len() as u64 * 2;
        if n == 0 {
            return Ok((Vec::new(), 0.0));
        }
        let slice = rb.slice(0..n * 8);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        ctx.wait_idle()?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let ticks: Vec<u64> = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Readback(format!("{e:?}")))?;
            bytemuck::pod_collect_to_vec(&view)
        };
        rb.unmap();
        let period = self.period_ns as f64;
        let passes = self
            .names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let dt = ticks[2 * i + 1].saturating_sub(ticks[2 * i]);
                (*name, dt as f64 * period * 1e-6)
            })
            .collect();
        let first = ticks.iter().step_by(2).copied().min().unwrap_or(0);
        let last = ticks.iter().skip(1).step_by(2).copied().max().unwrap_or(0);
        Ok((passes, last.saturating_sub(first) as f64 * period * 1e-6))
    }
}
