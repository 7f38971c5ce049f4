// The α solve pass: one invocation per pixel reads the optimal-MIS sums,
// solves A α = b robustly and writes [F.rgb, cond, α (3N)]. Twin of
// src/mis/optimal.rs `solve` (see there for the rule and its thresholds):
// Jacobi scaling, cyclic Jacobi eigen-decomposition, pseudo-inverse keeping
// λ > EIGEN_REL_TOL·λ_max; non-finite input or output → α = 0 (balance).

// The generated prelude (src/gpu/wgsl_prelude.rs) declares the float type
// `real` (f32, portable default, or f64 where the adapter has SHADER_F64) and
// the constants of src/mis/optimal.rs: EIGEN_REL_TOL; MIN_SAMPLES_PER_TECHNIQUE
// (α is fitted only once a pixel has this many camera samples per technique;
// before, the balance estimate α = 0 is used); JACOBI_SWEEPS; JACOBI_TOL (a
// rotation is skipped when |m_pq| ≤ JACOBI_TOL·sqrt(|m_pp m_qq|), Rutishauser's
// test: the unit roundoff of `real`).

// N fixed when the pipeline is built (0: read from SolveParams). With N fixed,
// every loop over techniques has constant bounds (`for q = 0..N` with
// `if (q > p)`, never `for q = p + 1..N`, which does not unroll), so the
// matrices are indexed by constants and stay in registers instead of per-lane
// scratch memory on software rasterisers.
override N_FIXED: u32 = 0u;

struct SolveParams {
    width: u32,
    height: u32,
    n: u32,
    stride: u32,
    // Samples per technique n_k per camera sample.
    counts: array<vec4u, 2>,
    // Paths (src/pixel_layout.rs): (optimal systems per pixel, offset of the
    // path block [G_1, then G, A, b per further system] in a pixel's sums,
    // floats per further system, 1 with paths).
    path: vec4u,
    // Floats per pixel in the solved buffer (PixelLayout::solved_stride).
    solved_stride: u32,
    // Adaptive allocation: offset of [Σ f S (3), Σ W̃ (N), M_k (N)] in a
    // pixel's sums (0: none, Σ W and Σ f S from A and b).
    alloc: u32,
}

@group(0) @binding(0) var<uniform> sp: SolveParams;
@group(0) @binding(1) var<storage, read> sums: array<f32>;
@group(0) @binding(2) var<storage, read_write> solved: array<f32>;

fn finite(x: real) -> bool { return x == x && abs(x) < 3.0e38; }
fn technique_count(k: u32) -> real { return real(sp.counts[k / 4u][k % 4u]); }

@compute @workgroup_size(64, 1, 1)
fn solve(@builtin(global_invocation_id) gid: vec3u) {
    // A 2D grid of 64-wide groups when one dimension cannot hold all pixels.
    let pixel = gid.x + gid.y * 65535u * 64u;
    if (pixel >= sp.width * sp.height) { return; }
    let n = select(sp.n, N_FIXED, N_FIXED > 0u);
    let pixel_base = pixel * sp.stride;
    let systems = max(sp.path.x, 1u);
    let out = pixel * sp.solved_stride;
    let count = real(sums[pixel_base + SUM_COUNT]);
    var f = vec3<real>(0.0);
    // One system per path vertex (one for direct light): system k ≥ 2 keeps
    // its A and b at the same offsets from its own base, its vertex groups
    // G just before them, G_1 starts the path block (Eq. 16 with Σ α · G / M;
    // direct light: G = M).
    for (var sys = 0u; sys < systems; sys++) {
        let base = sums_system_base(pixel_base, sp.path.y, sp.path.z, sys);
        var groups = count;
        if (sp.path.w != 0u) { groups = real(sums[sums_groups_index(pixel_base, sp.path.y, sp.path.z, sys)]); }
        var m: array<real, 64>;
        var v: array<real, 64>;
        var d: array<real, 8>;
        var b: array<vec3<real>, 8>;
        var ok = count >= MIN_SAMPLES_PER_TECHNIQUE * real(n);
        let bbase = base + sums_b_index(n, 0u);
        for (var j = 0u; j < n; j++) {
            b[j] = vec3<real>(vec3f(sums[bbase + 3u * j], sums[bbase + 3u * j + 1u], sums[bbase + 3u * j + 2u]));
            ok = ok && finite(b[j].x) && finite(b[j].y) && finite(b[j].z);
            for (var k = 0u; k < n; k++) {
                if (k >= j) {
                    let a = real(sums[base + sums_a_index(n, j, k)]);
                    ok = ok && finite(a);
                    m[j * 8u + k] = a;
                    m[k * 8u + j] = a;
                }
            }
        }
        // Σ W_j = Σ_k n_k A_jk and Σ f S = Σ_j n_j b_j: every record's weights
        // have Σ_k n_k W_k = 1 (the sums have no slots for them).
        var sum_w: array<real, 8>;
        var sum_fs = vec3<real>(0.0);
        // M_k / G: with adaptive allocation the groups that drew k
        // (mis/allocated.rs: F = (Σ α_k M_k + Σ f S − α·Σ W̃) / M), else 1.
        var drawn: array<real, 8>;
        for (var j = 0u; j < n; j++) {
            sum_fs += technique_count(j) * b[j];
            var w = real(0.0);
            for (var k = 0u; k < n; k++) { w += technique_count(k) * m[j * 8u + k]; }
            sum_w[j] = w;
            drawn[j] = real(1.0);
        }
        // Paths: M_k counts the system's groups that drew k (Σ α_k M_k / M
        // = Σ α_k (M_k / G) G / M).
        if (sp.alloc != 0u) {
            let o = pixel_base + sums_allocated_index(sp.alloc, n, sys);
            sum_fs = vec3<real>(vec3f(sums[o], sums[o + 1u], sums[o + 2u]));
            for (var j = 0u; j < n; j++) {
                sum_w[j] = real(sums[o + 3u + j]);
                drawn[j] = select(real(0.0), real(sums[o + 3u + n + j]) / groups, groups > 0.0);
            }
        }
        // Jacobi scaling Â = D A D.
        for (var j = 0u; j < n; j++) {
            let ajj = m[j * 8u + j];
            d[j] = select(real(0.0), inverseSqrt(ajj), ajj > 0.0);
        }
        for (var j = 0u; j < n; j++) {
            for (var k = 0u; k < n; k++) {
                m[j * 8u + k] *= d[j] * d[k];
                v[j * 8u + k] = select(real(0.0), real(1.0), j == k);
            }
        }
        // Cyclic Jacobi eigenvalue algorithm.
        for (var sweep = 0u; sweep < JACOBI_SWEEPS; sweep++) {
            if (!ok) { break; }
            var rotated = false;
            for (var p = 0u; p < n; p++) {
                for (var q = 0u; q < n; q++) {
                    // m[p][q] for q > p (the upper triangle); 0 when q ≤ p.
                    let mpq = select(real(0.0), m[p * 8u + q], q > p);
                    if (abs(mpq) > JACOBI_TOL * sqrt(abs(m[p * 8u + p] * m[q * 8u + q]))) {
                        rotated = true;
                        let theta = (m[q * 8u + q] - m[p * 8u + p]) / (2.0 * mpq);
                        var t = real(1.0);
                        if (theta != 0.0) { t = sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0)); }
                        let c = inverseSqrt(t * t + 1.0);
                        let s = t * c;
                        for (var k = 0u; k < n; k++) {
                            let mkp = m[k * 8u + p];
                            let mkq = m[k * 8u + q];
                            m[k * 8u + p] = c * mkp - s * mkq;
                            m[k * 8u + q] = s * mkp + c * mkq;
                        }
                        for (var k = 0u; k < n; k++) {
                            let mpk = m[p * 8u + k];
                            let mqk = m[q * 8u + k];
                            m[p * 8u + k] = c * mpk - s * mqk;
                            m[q * 8u + k] = s * mpk + c * mqk;
                        }
                        for (var k = 0u; k < n; k++) {
                            let vkp = v[k * 8u + p];
                            let vkq = v[k * 8u + q];
                            v[k * 8u + p] = c * vkp - s * vkq;
                            v[k * 8u + q] = s * vkp + c * vkq;
                        }
                    }
                }
            }
            if (!rotated) { break; }
        }
        var lmax = real(0.0);
        for (var j = 0u; j < n; j++) { lmax = max(lmax, m[j * 8u + j]); }
        ok = ok && lmax > 0.0;
        var alpha: array<vec3<real>, 8>;
        var kept_min = real(3.0e38);
        var dropped = false;
        for (var e = 0u; e < n; e++) {
            let l = m[e * 8u + e];
            if (l <= EIGEN_REL_TOL * lmax) {
                dropped = true;
            } else {
                kept_min = min(kept_min, l);
                var proj = vec3<real>(0.0);
                for (var j = 0u; j < n; j++) { proj += b[j] * (d[j] * v[j * 8u + e]); }
                proj /= l;
                for (var j = 0u; j < n; j++) { alpha[j] += proj * (d[j] * v[j * 8u + e]); }
            }
        }
        for (var j = 0u; j < n; j++) {
            ok = ok && finite(alpha[j].x) && finite(alpha[j].y) && finite(alpha[j].z);
            if (d[j] == 0.0) { dropped = true; }
        }
        var cond = real(-1.0);
        if (!ok) {
            for (var j = 0u; j < n; j++) { alpha[j] = vec3<real>(0.0); }
        } else if (dropped) {
            cond = 3.0e38;
        } else {
            cond = lmax / kept_min;
        }
        // Eq. 16: F = Σ Le / M + Σ α + (Σ f S − α·Σ W) / M, plus each further
        // system's Σ α G / M + (Σ f S − α·Σ W) / M.
        if (count > 0.0) {
            var sa = vec3<real>(0.0);
            var aw = vec3<real>(0.0);
            for (var j = 0u; j < n; j++) {
                sa += alpha[j] * drawn[j];
                aw += alpha[j] * sum_w[j];
            }
            let fs = sum_fs;
            if (sys == 0u) {
                let le = vec3<real>(vec3f(sums[base], sums[base + 1u], sums[base + 2u]));
                // groups / count is exactly 1 for direct light.
            f = le / count + sa * (groups / count) + (fs - aw) / count;
                if (!(finite(f.x) && finite(f.y) && finite(f.z))) { f = (le + fs) / count; cond = -1.0; }
            } else {
                var fk = sa * (groups / count) + (fs - aw) / count;
                if (!(finite(fk.x) && finite(fk.y) && finite(fk.z))) { fk = fs / count; }
                f += fk;
            }
        }
        if (sys == 0u) { solved[out + SOLVED_COND] = f32(min(cond, real(3.0e38))); }
        for (var j = 0u; j < n; j++) {
            let a = out + solved_alpha_index(n, sys, j);
            solved[a] = f32(alpha[j].x);
            solved[a + 1u] = f32(alpha[j].y);
            solved[a + 2u] = f32(alpha[j].z);
        }
    }
    solved[out] = f32(f.x);
    solved[out + 1u] = f32(f.y);
    solved[out + 2u] = f32(f.z);
}
