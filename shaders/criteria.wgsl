// Mirror of src/model/criteria.rs: windowed criteria with ring buffers. The rings live in a
// storage buffer (kernel.wgsl: `rings[scenario]`), not in the scenario's local state: a
// dynamically indexed array inside a local struct sends the whole struct to scratch memory on
// lavapipe (and spills on GPUs); the samples are rare, so global memory costs nothing here.

// HIC_RING, CLIP_RING, ASI_RING: constants.wgsl (generated).

struct Criteria {
    hic_samples: u32,
    hic_last_g: f32,
    hic15: f32,
    clip_samples: u32,
    clip_g: f32,
    asi_samples: u32,
    asi_last_g: f32,
    asi: f32,
}

struct Rings {
    hic_cum: array<f32, HIC_RING>,
    clip_ring: array<f32, CLIP_RING>,
    asi_cum: array<f32, ASI_RING>,
}

fn criteria_new() -> Criteria {
    var cr: Criteria;
    return cr;
}

// The trapezoid running integral one sample on: `prev` plus the mean of the last and this
// sample over `dt`, from 0 at the first sample (HIC and ASI keep it in their rings).
fn running_integral(prev: f32, last: f32, x: f32, dt: f32, first: bool) -> f32 {
    return select(prev + 0.5 * (last + x) * dt, 0.0, first);
}

fn hic_sample(cr: ptr<function, Criteria>, head_g: f32) {
    let dt = p.criteria_period_s;
    let n = (*cr).hic_samples;
    let prev = rings[scenario].hic_cum[(n + HIC_RING - 1u) % HIC_RING];
    let cum = running_integral(prev, (*cr).hic_last_g, head_g, dt, n == 0u);
    rings[scenario].hic_cum[n % HIC_RING] = cum;
    for (var k = 1u; k <= p.hic_window_samples; k++) {
        if (k <= n) {
            let width = f32(k) * dt;
            let avg = (cum - rings[scenario].hic_cum[(n - k) % HIC_RING]) / width;
            let hic = width * avg * avg * sqrt(max(avg, 0.0));
            (*cr).hic15 = max((*cr).hic15, hic);
        }
    }
    (*cr).hic_last_g = head_g;
    (*cr).hic_samples = n + 1u;
}

fn clip_sample(cr: ptr<function, Criteria>, chest_g: f32) {
    let n = (*cr).clip_samples;
    rings[scenario].clip_ring[n % CLIP_RING] = chest_g;
    let w = p.clip_window_samples;
    if (n >= w) {
        var lowest = chest_g;
        for (var k = 1u; k <= w; k++) {
            lowest = min(lowest, rings[scenario].clip_ring[(n - k) % CLIP_RING]);
        }
        (*cr).clip_g = max((*cr).clip_g, lowest);
    }
    (*cr).clip_samples = n + 1u;
}

fn asi_sample(cr: ptr<function, Criteria>, decel_g: f32) {
    let dt = p.criteria_period_s;
    let n = (*cr).asi_samples;
    let prev = rings[scenario].asi_cum[(n + ASI_RING - 1u) % ASI_RING];
    let cum = running_integral(prev, (*cr).asi_last_g, decel_g, dt, n == 0u);
    rings[scenario].asi_cum[n % ASI_RING] = cum;
    let w = p.asi_window_samples;
    if (n >= w) {
        let avg = (cum - rings[scenario].asi_cum[(n - w) % ASI_RING]) / (f32(w) * dt);
        (*cr).asi = max((*cr).asi, abs(avg) / p.asi_limit_g);
    }
    (*cr).asi_last_g = decel_g;
    (*cr).asi_samples = n + 1u;
}
