//! GPU faults that no error scope catches: wgpu's default handler panics on an uncaptured error,
//! and a lost device (driver reset, GPU removed, out of memory) says so only through a callback.
//! [`Faults`] records both so that the next [`super::GpuContext::wait_idle`] or
//! [`super::GpuContext::checked`] returns them as a [`GpuError`]: a headless render ends with a
//! message and a non-zero exit instead of a panic. (The viewer installs its own error handler,
//! and on a lost device makes a new one: `viewer::device_loss`.)

use std::sync::{Arc, Mutex};

use super::GpuError;

/// The record of uncaptured errors and device loss; clones share it. `Default` records nothing
/// (what a host's device gets, see [`super::GpuContext::from_host`]); [`Faults::watch`] fills it.
#[derive(Clone, Debug, Default)]
pub struct Faults {
    log: Arc<Mutex<FaultLog>>,
}

#[derive(Debug, Default)]
struct FaultLog {
    /// Kept once set: a lost device stays lost.
    lost: Option<String>,
    /// Uncaptured errors since the last [`Faults::check`].
    errors: Vec<String>,
}

impl Faults {
    /// Installs the uncaptured-error handler and the device-lost callback on `device`.
    pub fn watch(device: &wgpu::Device) -> Faults {
        let faults = Faults::default();
        let log = faults.log.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            log::error!("GPU error: {e}");
            if let Ok(mut l) = log.lock() {
                l.errors.push(e.to_string());
            }
        }));
        let log = faults.log.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = log.lock() {
                let detail = if message.is_empty() { String::new() } else { format!(": {message}") };
                l.lost.get_or_insert_with(|| {
                    format!(
                        "{reason:?}{detail} (a driver reset, or the GPU ran out of memory: try again, \
                         or with a smaller image or --irradiance-size)"
                    )
                });
            }
        });
        faults
    }

    /// Why the device was lost, once it was (the reason stays).
    pub fn lost(&self) -> Option<String> {
        let l = self.log.lock().unwrap_or_else(|p| p.into_inner());
        l.lost.clone()
    }

    /// `Err` if the device was lost, or with the first uncaptured error since the last call
    /// (the others are logged).
    pub fn check(&self) -> Result<(), GpuError> {
        let mut l = self.log.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(lost) = &l.lost {
            return Err(GpuError::Lost(lost.clone()));
        }
        if l.errors.is_empty() {
            return Ok(());
        }
        let errors = std::mem::take(&mut l.errors);
        let more = match errors.len() {
            1 => String::new(),
            n => format!(" (and {} more)", n - 1),
        };
        Err(GpuError::Validation {
            what: "a GPU operation".into(),
            message: format!("{}{more}", errors[0]),
        })
    }
}
