// Per-pixel sums, portable path: f32 add by a compare-exchange loop on u32 bits.
// `sums: array<atomic<u32>>` is a generated binding (src/gpu/features.rs).

fn sum_add(i: u32, v: f32) {
    if (v == 0.0) { return; }
    var old = atomicLoad(&sums[i]);
    loop {
        let r = atomicCompareExchangeWeak(&sums[i], old, bitcast<u32>(bitcast<f32>(old) + v));
        if (r.exchanged) { break; }
        old = r.old_value;
    }
}
