//! wgpu 30's CPU cost of a compute dispatch by what its bind group holds: K storage buffers, K
//! sampled 2D textures, or K single-layer views of one array texture (one layer written), plus a
//! storage output; N dispatches in one pass, record + finish timed (median), back to back and
//! each submitted and waited for.
use std::time::Instant;
fn main() {
    let inst = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(inst.request_adapter(&Default::default())).unwrap();
    let (device, queue) = pollster::block_on(adapter.request_device(&Default::default())).unwrap();
    let n: u32 = std::env::args().nth(1).map(|s| s.parse().unwrap()).unwrap_or(20);
    
    let tex = |layers: u32, usage| device.create_texture(&wgpu::TextureDescriptor {
        label: None, size: wgpu::Extent3d { width: 8, height: 8, depth_or_array_layers: layers }, mip_level_count: 1,
        sample_count: 1, dimension: wgpu::TextureDimension::D2, format: wgpu::TextureFormat::Rgba16Float, usage, view_formats: &[] });
    let usage = wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING;
    for kind in ["buf", "tex", "arr"] {
        for &k in if kind == "buf" { &[0u32, 3, 6][..] } else { &[0u32, 1, 3, 6, 12][..] } {
            let mut entries = Vec::new();
            for b in 0..k {
                entries.push(wgpu::BindGroupLayoutEntry { binding: b, visibility: wgpu::ShaderStages::COMPUTE, count: None,
                    ty: if kind == "buf" { wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: true }, has_dynamic_offset: false, min_binding_size: None } }
                        else { wgpu::BindingType::Texture { sample_type: wgpu::TextureSampleType::Float { filterable: false }, view_dimension: wgpu::TextureViewDimension::D2, multisampled: false } } });
            }
            entries.push(wgpu::BindGroupLayoutEntry { binding: 20, visibility: wgpu::ShaderStages::COMPUTE, count: None,
                ty: if kind == "buf" { wgpu::BindingType::Buffer { ty: wgpu::BufferBindingType::Storage { read_only: false }, has_dynamic_offset: false, min_binding_size: None } }
                    else { wgpu::BindingType::StorageTexture { access: wgpu::StorageTextureAccess::WriteOnly, format: wgpu::TextureFormat::Rgba16Float, view_dimension: wgpu::TextureViewDimension::D2 } } });
            let bgl = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: None, entries: &entries });
            let src = if kind == "buf" { "@group(0) @binding(20) var<storage, read_write> b: array<u32>; @compute @workgroup_size(64) fn main(@builtin(global_invocation_id) g: vec3<u32>) { if g.x < 4u { b[g.x] = g.x; } }" }
                else { "@group(0) @binding(20) var b: texture_storage_2d<rgba16float, write>; @compute @workgroup_size(8, 8) fn main(@builtin(global_invocation_id) g: vec3<u32>) { textureStore(b, g.xy, vec4<f32>(1.0)); }" };
            let sm = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: None, source: wgpu::ShaderSource::Wgsl(src.into()) });
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor { label: None, bind_group_layouts: &[Some(&bgl)], immediate_size: 0 });
            let pipe = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: None, layout: Some(&pl), module: &sm, entry_point: Some("main"), compilation_options: Default::default(), cache: None });
            // Two bind groups, ping-ponging: group i writes output i and reads the rest.
            let bufs: Vec<wgpu::Buffer> = (0..k + 2).map(|_| device.create_buffer(&wgpu::BufferDescriptor { label: None, size: 256, usage: wgpu::BufferUsages::STORAGE, mapped_at_creation: false })).collect();
            let texs: Vec<wgpu::Texture> = (0..k + 2).map(|_| tex(1, usage)).collect();
            let array = tex(k + 2, usage);
            let views: Vec<wgpu::TextureView> = (0..k + 2).map(|i| match kind {
                "arr" => array.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2), base_array_layer: i, array_layer_count: Some(1), ..Default::default() }),
                _ => texs[i as usize].create_view(&Default::default()) }).collect();
            let bgs: Vec<wgpu::BindGroup> = (0..2u32).map(|i| {
                let out = i; // writes slot i, reads slots 2..k+2
                let mut e: Vec<wgpu::BindGroupEntry> = (0..k).map(|b| wgpu::BindGroupEntry { binding: b, resource: if kind == "buf" { bufs[(b + 2) as usize].as_entire_binding() } else { wgpu::BindingResource::TextureView(&views[(b + 2) as usize]) } }).collect();
                e.push(wgpu::BindGroupEntry { binding: 20, resource: if kind == "buf" { bufs[out as usize].as_entire_binding() } else { wgpu::BindingResource::TextureView(&views[out as usize]) } });
                device.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &bgl, entries: &e })
            }).collect();
            for wait in [false, true] {
                let mut t = Vec::new();
                for rep in 0..3000 {
                    let t0 = Instant::now();
                    let mut enc = device.create_command_encoder(&Default::default());
                    {
                        let mut p = enc.begin_compute_pass(&Default::default());
                        p.set_pipeline(&pipe);
                        for d in 0..n { p.set_bind_group(0, &bgs[(d % 2) as usize], &[]); p.dispatch_workgroups(1, 1, 1); }
                    }
                    let cb = enc.finish();
                    let dt = t0.elapsed().as_secs_f64() * 1e3;
                    if wait { queue.submit([cb]); device.poll(wgpu::PollType::wait_indefinitely()).unwrap(); } else { drop(cb); if rep % 50 == 0 { device.poll(wgpu::PollType::wait_indefinitely()).unwrap(); } }
                    if rep >= 100 { t.push(dt); }
                }
                t.sort_by(|a, b| a.partial_cmp(b).unwrap());
                println!("{kind} K={k:2} wait={wait}: {n} dispatches {:.4} ms median, {:.2} us a dispatch", t[t.len() / 2], t[t.len() / 2] * 1e3 / n as f64);
            }
        }
    }
}
