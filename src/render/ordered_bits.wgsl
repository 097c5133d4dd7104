// A float's bits ordered as the float is, so that an atomic max or min on the bits keeps the
// largest or smallest value (a float's bits order as unsigned only where it is not negative):
// the compute shadow maps keep the nearest surface to the light by them (shadow_compute.wgsl),
// and the frame reads the distances back (common.wgsl).
fn ordered_bits(x: f32) -> u32 {
    let b = bitcast<u32>(x);
    return select(b | 0x80000000u, ~b, (b & 0x80000000u) != 0u);
}

// The float whose ordered bits are o.
fn from_ordered_bits(o: u32) -> f32 {
    return bitcast<f32>(select(~o, o & 0x7fffffffu, (o & 0x80000000u) != 0u));
}
