// The environment map (twin of src/scene/env.rs): Mitsuba's envmap
// convention, bilinear radiance between texel centres, and its sampling
// density (a row CDF, then the row's column CDF, each inverted by the same
// bisection as `environment::invert_cdf`; a point uniform in the texel).
// Layout of `env_map` (`Environment::records`, src/scene/env.rs): [0] = (W, H, cos ρ, sin ρ),
// [1 + j W + i] = (radiance, pmf) of texel (i, j), then the CDFs as floats.

const HAS_ENV: bool = true;

fn env_size() -> vec2u { return vec2u(env_map_at(0).xy); }

// R(±ρ) d about +Y: `sign` −1 is world → map, +1 map → world.
fn env_rotate(d: vec3f, sign: f32) -> vec3f {
    let c = env_map_at(0).z;
    let s = env_map_at(0).w * sign;
    return vec3f(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
}

fn env_texel(i: i32, j: i32, wh: vec2u) -> vec4f {
    let w = i32(wh.x);
    let ii = ((i % w) + w) % w;
    let jj = clamp(j, 0, i32(wh.y) - 1);
    return env_map_at(1u + u32(jj) * wh.x + u32(ii));
}

// atan2 from +, ×, / and sqrt only, the same on every driver (drivers'
// own atan2 and acos differ by up to 2^-11: a direction near a texel's edge
// then reads the neighbour on one driver and not another); the polynomial
// (Abramowitz & Stegun 4.4.49) is within 1e-5 rad of atan.
fn env_atan2(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    let a = min(ax, ay) / max(max(ax, ay), 1e-30);
    let s = a * a;
    var r = a * (0.999866 + s * (-0.3302995 + s * (0.180141 + s * (-0.085133 + s * 0.0208351))));
    r = select(r, 0.5 * PI - r, ay > ax);
    r = select(r, PI - r, x < 0.0);
    return select(r, -r, y < 0.0);
}

// sin from +, × only on [-π, π] after a reduction by 2π (Taylor to x^11,
// within 4e-8 on [-π/2, π/2] after folding), the same on every driver.
fn env_sin(x: f32) -> f32 {
    var r = x - 2.0 * PI * round(x / (2.0 * PI));
    r = select(r, PI - r, r > 0.5 * PI);
    r = select(r, -PI - r, r < -0.5 * PI);
    let q = r * r;
    return r * (1.0 + q * (-1.0 / 6.0 + q * (1.0 / 120.0 + q * (-1.0 / 5040.0 + q * (1.0 / 362880.0 + q * (-1.0 / 39916800.0))))));
}
fn env_cos(x: f32) -> f32 { return env_sin(x + 0.5 * PI); }

// (u, v) of a world direction.
fn env_uv(d: vec3f) -> vec2f {
    let m0 = env_rotate(d, -1.0);
    let m = m0 / sqrt(dot(m0, m0));
    let u = fract(env_atan2(m.x, -m.z) / (2.0 * PI) + 1.0);
    let y = clamp(m.y, -1.0, 1.0);
    return vec2f(u, env_atan2(sqrt(max(1.0 - y * y, 0.0)), y) / PI);
}

// Radiance arriving from world direction d.
fn env_radiance(d: vec3f) -> vec3f {
    let wh = env_size();
    if (wh.x == 0u) { return vec3f(0.0); }
    let uv = env_uv(d);
    let x = uv.x * f32(wh.x) - 0.5;
    let y = uv.y * f32(wh.y) - 0.5;
    let i = i32(floor(x));
    let j = i32(floor(y));
    let fx = x - floor(x);
    let fy = y - floor(y);
    let top = env_texel(i, j, wh).xyz * (1.0 - fx) + env_texel(i + 1, j, wh).xyz * fx;
    let bottom = env_texel(i, j + 1, wh).xyz * (1.0 - fx) + env_texel(i + 1, j + 1, wh).xyz * fx;
    return top * (1.0 - fy) + bottom * fy;
}

fn env_cdf_at(k: u32) -> f32 {
    let wh = env_size();
    let f = 4u * (1u + wh.x * wh.y) + k;
    return env_map_at(f / 4u)[f % 4u];
}

// The largest k < n with cdf[base + k] ≤ u.
fn env_invert(base: u32, n: u32, u: f32) -> u32 {
    var lo = 0u;
    var hi = n;
    loop {
        if (hi - lo <= 1u) { break; }
        let mid = (lo + hi) / 2u;
        if (env_cdf_at(base + mid) <= u) { lo = mid; } else { hi = mid; }
    }
    return lo;
}

// Density per solid angle of `env_sample` toward world direction d.
fn env_pdf(d: vec3f) -> f32 {
    let wh = env_size();
    if (wh.x == 0u) { return 0.0; }
    let uv = env_uv(d);
    let i = min(u32(uv.x * f32(wh.x)), wh.x - 1u);
    let j = min(u32(uv.y * f32(wh.y)), wh.y - 1u);
    let s = env_sin(PI * uv.y);
    if (!(s > 0.0)) { return 0.0; }
    return env_map_at(1u + j * wh.x + i).w * f32(wh.x * wh.y) / (2.0 * PI * PI * s);
}

struct EnvSample {
    d: vec3f,
    // 0: failed.
    pdf: f32,
}

fn env_sample(u: vec4f) -> EnvSample {
    let wh = env_size();
    // No map (a scene without one, `env` in the set): every sample fails.
    if (wh.x == 0u) { return EnvSample(vec3f(0.0, 1.0, 0.0), 0.0); }
    let j = env_invert(0u, wh.y, u.x);
    let i = env_invert(wh.y + 1u + j * (wh.x + 1u), wh.x, u.y);
    let pmf = env_map_at(1u + j * wh.x + i).w;
    let uu = (f32(i) + u.z) / f32(wh.x);
    let vv = (f32(j) + u.w) / f32(wh.y);
    let theta = PI * vv;
    let phi = 2.0 * PI * uu;
    let s = env_sin(theta);
    if (!(pmf > 0.0) || !(s > 0.0)) { return EnvSample(vec3f(0.0, 1.0, 0.0), 0.0); }
    let m = vec3f(s * env_sin(phi), env_cos(theta), -s * env_cos(phi));
    return EnvSample(env_rotate(m, 1.0), pmf * f32(wh.x * wh.y) / (2.0 * PI * PI * s));
}

// The environment as a technique, the unit the generated `technique_*`
// switches call (twin of src/reference/env.rs): a direction from the map's
// density; it arrives when its ray hits nothing.
fn env_technique_sample(sh: Shading, tag: u32, u: vec4f) -> Draw {
    let es = env_sample(u);
    var dr: Draw;
    dr.wi = es.d;
    dr.d = es.d;
    dr.tmax = 3.0e38;
    dr.shadow = true;
    dr.dst = NONE;
    dr.failed = !(es.pdf > 0.0) || dot(sh.n, dr.wi) <= 0.0 || below_surface(sh, dr.wi);
    if (HAS_TRANSMISSION) { if (rough_on()) { dr.failed = !(es.pdf > 0.0) || !rough_admits(sh, dr.wi); } }
    return dr;
}

fn env_technique_landing(sh: Shading, dr: Draw, hit: Hit) -> Landing {
    var l: Landing;
    l.failed = dr.failed || hit.tri != NONE;
    l.to_env = !l.failed;
    l.tri = NONE;
    return l;
}

fn env_technique_pdf(tag: u32, sh: Shading, wi: vec3f, l: Landing) -> f32 {
    if (l.to_env) { return env_pdf(wi); }
    return 0.0;
}
