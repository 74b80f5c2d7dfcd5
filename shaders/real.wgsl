// Mirror of the SinCos part of src/model/real.rs (the rest are WGSL builtins): an angle's
// (sin, cos) as a vec2, x = sin, y = cos, computed once and shared.

fn sincos(th: f32) -> vec2<f32> {
    return vec2<f32>(sin(th), cos(th));
}

fn angle_sub(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.y - a.y * b.x, a.y * b.y + a.x * b.x);
}

fn angle_add(a: vec2<f32>, b: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(a.x * b.y + a.y * b.x, a.y * b.y - a.x * b.x);
}
