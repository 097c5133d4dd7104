#[test]
fn probe_features() {
    let ctx = dermis::gpu::GpuContext::headless(&dermis::gpu::AdapterChoice::from_env_or(None)).unwrap();
    eprintln!("FEATURES {:?}", ctx.adapter.features().contains(wgpu::Features::SHADER_INT64_ATOMIC_MIN_MAX));
    eprintln!("INT64 {:?}", ctx.adapter.features().contains(wgpu::Features::SHADER_INT64));
}
