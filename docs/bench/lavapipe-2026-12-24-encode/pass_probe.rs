//! wgpu alone: the CPU time to record and finish N trivial dispatches as N compute passes and as
//! one (issue 17, ninth round; docs/PERFORMANCE.md). A scratch crate with `wgpu = "30"` and
//! `pollster = "1"`: `cargo run --release -- 12`.

use std::time::Instant;
fn main() {
    let inst = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(inst.request_adapter(&Default::default())).unwrap();
    let (device, queue) = pollster::block_on(adapter.request_device(&Default::default())).unwrap();
    let sm = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: None, source: wgpu::ShaderSource::Wgsl(
        "@group(0) @binding(0) var<storage, read> a: array<u32>; @group(0) @binding(1) var<storage, read_write> b: array<u32>;
         @compute @workgroup_size(64) fn main(@builtin(global_invocation_id) g: vec3<u32>) { if g.x < 64u { b[g.x] = a[g.x] + 1u; } }".into()) });
    let pipe = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: None, layout: None, module: &sm, entry_point: Some("main"), compilation_options: Default::default(), cache: None });
    let bufs: Vec<wgpu::Buffer> = (0..2).map(|_| device.create_buffer(&wgpu::BufferDescriptor { label: None, size: 256, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false })).collect();
    let bgl = pipe.get_bind_group_layout(0);
    let bgs: Vec<wgpu::BindGroup> = (0..2).map(|i| device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &bgl, entries: &[
        wgpu::BindGroupEntry { binding: 0, resource: bufs[i].as_entire_binding() },
        wgpu::BindGroupEntry { binding: 1, resource: bufs[1 - i].as_entire_binding() }] })).collect();
    let n: usize = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(12);
    for wait in [false, true] {
        for passes in [n, 1] {
            let mut t = Vec::new();
            for rep in 0..600 {
                let t0 = Instant::now();
                let mut enc = device.create_command_encoder(&Default::default());
                if passes == 1 {
                    let mut p = enc.begin_compute_pass(&Default::default());
                    p.set_pipeline(&pipe);
                    for k in 0..n { p.set_bind_group(0, &bgs[k % 2], &[]); p.dispatch_workgroups(1, 1, 1); }
                } else {
                    for k in 0..n { let mut p = enc.begin_compute_pass(&Default::default()); p.set_pipeline(&pipe); p.set_bind_group(0, &bgs[k % 2], &[]); p.dispatch_workgroups(1, 1, 1); }
                }
                let cb = enc.finish();
                let dt = t0.elapsed().as_secs_f64() * 1e3;
                if wait { queue.submit([cb]); device.poll(wgpu::PollType::wait_indefinitely()).unwrap(); } else { drop(cb); }
                if rep >= 100 { t.push(dt); }
            }
            t.sort_by(|a, b| a.partial_cmp(b).unwrap());
            println!("wait {wait} {n} dispatches in {passes} pass(es): median {:.4} ms", t[t.len() / 2]);
        }
    }
}
