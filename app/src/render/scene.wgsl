// The 3D view's shaders: lit triangles, particle sprites, lines, and the blit of
// the finished picture into egui's render pass. Colours are sRGB-encoded values
// shaded directly (the picture is an sRGB image; no linear-space lighting).

struct Globals {
    view_proj: mat4x4<f32>,
    // Unit vector towards the eye, w: world offset of lines towards the eye (m).
    eye_dir: vec4<f32>,
    right: vec4<f32>,
    up: vec4<f32>,
    // Unit vector towards the light.
    light: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;

struct MeshOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) colour: vec4<f32>,
    @location(1) normal: vec3<f32>,
};

@vertex
fn vs_mesh(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @location(2) c: vec4<f32>) -> MeshOut {
    var out: MeshOut;
    out.pos = g.view_proj * vec4<f32>(p, 1.0);
    out.colour = c;
    out.normal = n;
    return out;
}

@fragment
fn fs_mesh(v: MeshOut) -> @location(0) vec4<f32> {
    // Two-sided: a face lit the same from either side.
    let d = abs(dot(normalize(v.normal), g.light.xyz));
    let shade = 0.35 + 0.65 * d;
    return vec4<f32>(v.colour.rgb * shade, 1.0);
}

struct PointOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) colour: vec4<f32>,
    @location(1) uv: vec2<f32>,
};

@vertex
fn vs_point(
    @builtin(vertex_index) vi: u32,
    @location(0) centre: vec3<f32>,
    @location(1) radius: f32,
    @location(2) c: vec4<f32>,
) -> PointOut {
    // Two triangles: corners (-1,-1) (1,-1) (1,1) (-1,-1) (1,1) (-1,1).
    let k = vec2<f32>(f32((0x16u >> vi) & 1u), f32((0x34u >> vi) & 1u)) * 2.0 - 1.0;
    let world = centre + radius * (k.x * g.right.xyz + k.y * g.up.xyz + g.eye_dir.xyz);
    var out: PointOut;
    out.pos = g.view_proj * vec4<f32>(world, 1.0);
    out.colour = c;
    out.uv = k;
    return out;
}

@fragment
fn fs_point(v: PointOut) -> @location(0) vec4<f32> {
    let r2 = dot(v.uv, v.uv);
    if r2 > 1.0 {
        discard;
    }
    let shade = 0.45 + 0.55 * sqrt(1.0 - r2);
    return vec4<f32>(v.colour.rgb * shade, 1.0);
}

struct LineOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

@vertex
fn vs_line(@location(0) p: vec3<f32>, @location(1) c: vec4<f32>) -> LineOut {
    var out: LineOut;
    out.pos = g.view_proj * vec4<f32>(p + g.eye_dir.w * g.eye_dir.xyz, 1.0);
    out.colour = c;
    return out;
}

@fragment
fn fs_line(v: LineOut) -> @location(0) vec4<f32> {
    return vec4<f32>(v.colour.rgb, 1.0);
}

@group(0) @binding(0) var picture: texture_2d<f32>;
@group(0) @binding(1) var picture_sampler: sampler;

struct BlitOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_blit(@builtin(vertex_index) vi: u32) -> BlitOut {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((vi << 1u) & 2u), f32(vi & 2u));
    var out: BlitOut;
    out.pos = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_blit(v: BlitOut) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(picture, picture_sampler, v.uv).rgb, 1.0);
}

// For an sRGB render target: decode so the hardware's encode gives back the picture.
@fragment
fn fs_blit_srgb(v: BlitOut) -> @location(0) vec4<f32> {
    let c = textureSample(picture, picture_sampler, v.uv).rgb;
    let lin = select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
    return vec4<f32>(lin, 1.0);
}
