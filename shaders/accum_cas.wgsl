// Per-pixel sums, portable path: f32 add by a compare-exchange loop on u32 bits.
@group(0) @binding(8) var<storage, read_write> sums: array<atomic<u32>>;

fn sum_add(i: u32, v: f32) {
    if (v == 0.0) { return; }
    var old = atomicLoad(&sums[i]);
    loop {
        let r = atomicCompareExchangeWeak(&sums[i], old, bitcast<u32>(bitcast<f32>(old) + v));
        if (r.exchanged) { break; }
        old = r.old_value;
    }
}
