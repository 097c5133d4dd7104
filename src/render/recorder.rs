//! A frame's commands with its compute work in as few compute passes as the frame allows.
//!
//! wgpu 30 turns every compute pass into Vulkan command buffers of its own when the command
//! encoder finishes (the pass's, and one before it for the barriers it needs), and tracks each
//! pass's resources apart; on the H100's host a pass of a frame cost 3–10 µs of CPU time whatever
//! it dispatched (docs/PERFORMANCE.md, issue 17, tenth round). So the passes of a frame that run in
//! compute — the shadow maps, the irradiance, the Gaussian chain, the visibility buffer, the
//! composite, screen-space scattering and the tone map — are recorded as *sections* of one compute
//! pass, which stays open until a render pass or a copy needs the encoder.
//!
//! Each section is timed as a pass was: where the device writes timestamps inside passes
//! (`TIMESTAMP_QUERY_INSIDE_PASSES`) by two timestamps around it in the open pass; where it does
//! not, the section gets a compute pass of its own with the pass's timestamp writes. An untimed
//! frame always shares one pass.

use crate::gpu::timing::PassTimer;

/// The encoder of a frame and its open compute pass (see the module's documentation).
pub struct Recorder<'a> {
    encoder: &'a mut wgpu::CommandEncoder,
    timer: &'a mut PassTimer,
    pass: Option<wgpu::ComputePass<'static>>,
    /// The query index that ends the open section, written when the next section begins or the
    /// pass ends.
    section_end: Option<u32>,
    /// The open pass holds a section timed apart ([`Self::compute_apart`]): the next section
    /// begins a pass of its own.
    apart: bool,
}

impl<'a> Recorder<'a> {
    /// Records into `encoder`, timing sections with `timer`.
    pub fn new(encoder: &'a mut wgpu::CommandEncoder, timer: &'a mut PassTimer) -> Self {
        Self {
            encoder,
            timer,
            pass: None,
            section_end: None,
            apart: false,
        }
    }

    /// The compute pass to record section `name` into: the open pass, or a new one (timed as
    /// `name` where timestamps cannot be written inside passes).
    pub fn compute(&mut self, name: &'static str) -> &mut wgpu::ComputePass<'static> {
        self.section(name, false)
    }

    /// As [`Self::compute`], but where the frame is timed the section gets a compute pass of its
    /// own, timed by the pass's timestamp writes: its time then leaves out the barrier before it,
    /// as the floors it is compared with do (the Gaussian chain against `bench --ceilings`'s lone
    /// passes). In a section inside a pass the barrier that waits for the section before falls
    /// after its first timestamp (about 3 µs a section on the H100). Untimed, it shares the pass.
    pub fn compute_apart(&mut self, name: &'static str) -> &mut wgpu::ComputePass<'static> {
        self.section(name, true)
    }

    fn section(&mut self, name: &'static str, apart: bool) -> &mut wgpu::ComputePass<'static> {
        self.end_section();
        let timed = self.timer.enabled();
        let apart = apart && timed;
        let inside = self.timer.inside_passes() && !apart;
        let after_apart = std::mem::replace(&mut self.apart, apart);
        if (timed && !inside) || after_apart {
            self.pass = None;
        }
        let pass = match &mut self.pass {
            Some(pass) => pass,
            open => {
                let timestamp_writes = if inside {
                    None
                } else {
                    self.timer.compute_writes(name)
                };
                let pass = self
                    .encoder
                    .begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some(name),
                        timestamp_writes,
                    })
                    .forget_lifetime();
                open.insert(pass)
            }
        };
        if inside && let Some((query_set, begin)) = self.timer.slot(name) {
            pass.write_timestamp(query_set, begin);
            self.section_end = Some(begin + 1);
        }
        pass
    }

    /// The encoder, for a render pass, a copy or a clear: the open compute pass ends first.
    pub fn encoder(&mut self) -> &mut wgpu::CommandEncoder {
        self.end_pass();
        self.encoder
    }

    /// The encoder and the timer, for a render pass with timestamp writes (the open compute pass
    /// ends first).
    pub fn encoder_and_timer(&mut self) -> (&mut wgpu::CommandEncoder, &mut PassTimer) {
        self.end_pass();
        (self.encoder, self.timer)
    }

    /// The timer (whether it times steps apart, for instance).
    pub fn timer(&self) -> &PassTimer {
        self.timer
    }

    fn end_section(&mut self) {
        if let (Some(end), Some(pass), Some(query_set)) = (
            self.section_end.take(),
            &mut self.pass,
            self.timer.query_set(),
        ) {
            pass.write_timestamp(query_set, end);
        }
    }

    fn end_pass(&mut self) {
        self.end_section();
        self.pass = None;
        self.apart = false;
    }
}

impl Drop for Recorder<'_> {
    fn drop(&mut self) {
        self.end_pass();
    }
}
