// tapom's 3-D view: lit instanced shapes, screen-space thick lines, translucent polygons.
// One uniform block for the whole frame; world z is up.

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // xy: viewport size in pixels
    viewport: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) n0: vec3<f32>,
    @location(7) n1: vec3<f32>,
    @location(8) n2: vec3<f32>,
    @location(9) color: vec4<f32>,
};

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_mesh(v: MeshIn) -> MeshOut {
    let model = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let nmat = mat3x3<f32>(v.n0, v.n1, v.n2);
    let world = model * vec4<f32>(v.position, 1.0);
    var out: MeshOut;
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = normalize(nmat * v.normal);
    out.color = v.color;
    return out;
}

@fragment
fn fs_mesh(in: MeshOut) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    let to_eye = normalize(frame.eye.xyz - in.world);
    // two-sided: open meshes and hull facets seen from inside stay lit
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let key = normalize(vec3<f32>(0.4, 0.3, 0.85));
    let diffuse = max(dot(n, key), 0.0) * 0.6 + max(dot(n, to_eye), 0.0) * 0.3;
    let rgb = in.color.rgb * (0.25 + diffuse);
    return vec4<f32>(rgb, in.color.a);
}

struct LineIn {
    @builtin(vertex_index) corner: u32,
    @location(0) a: vec3<f32>,
    @location(1) b: vec3<f32>,
    @location(2) color: vec4<f32>,
    @location(3) width: f32,
};

struct FlatOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

// A line is a quad of two triangles, widened in screen space so it keeps its pixel width.
@vertex
fn vs_line(v: LineIn) -> FlatOut {
    var ca = frame.view_proj * vec4<f32>(v.a, 1.0);
    var cb = frame.view_proj * vec4<f32>(v.b, 1.0);
    // keep both ends in front of the camera
    let near = 1e-4;
    if (ca.w < near) {
        ca = mix(ca, cb, (near - ca.w) / (cb.w - ca.w));
    }
    if (cb.w < near) {
        cb = mix(cb, ca, (near - cb.w) / (ca.w - cb.w));
    }
    let size = frame.viewport.xy;
    let sa = ca.xy / ca.w * size * 0.5;
    let sb = cb.xy / cb.w * size * 0.5;
    var dir = sb - sa;
    if (length(dir) < 1e-6) {
        dir = vec2<f32>(1.0, 0.0);
    }
    let side = normalize(vec2<f32>(-dir.y, dir.x)) * v.width * 0.5;
    // corners: 0 1 2, 2 1 3 over (end, sign)
    var ends = array<f32, 6>(0.0, 1.0, 0.0, 0.0, 1.0, 1.0);
    var signs = array<f32, 6>(-1.0, -1.0, 1.0, 1.0, -1.0, 1.0);
    let t = ends[v.corner];
    let s = signs[v.corner];
    var c = mix(ca, cb, t);
    let offset = side * s / (size * 0.5) * c.w;
    c = vec4<f32>(c.xy + offset, c.z, c.w);
    // lines drawn on surfaces (loops, channel outlines) win the depth test
    c.z = c.z - 2e-4 * c.w;
    var out: FlatOut;
    out.clip = c;
    out.color = v.color;
    return out;
}

struct PolyIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
};

@vertex
fn vs_poly(v: PolyIn) -> FlatOut {
    var out: FlatOut;
    out.clip = frame.view_proj * vec4<f32>(v.position, 1.0);
    out.color = v.color;
    return out;
}

@fragment
fn fs_flat(in: FlatOut) -> @location(0) vec4<f32> {
    return in.color;
}
