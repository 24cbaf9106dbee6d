// Which image pixel an invocation renders. A frame's pass and the error probe take a grid:
// pixel = invocation * image.z + image.w (all of them, or the centre of each 8x8 block). The contrast probe,
// whose grid rides in the error probe's dispatch (lib/output.glsl),
// takes, in each block of its frame, the pixel whose colour differs most from any of its four neighbours'
// (over RGBA, the frame's own pixels read back from VC_BINDING_FRAME_PIXELS): the march's error
// concentrates where the image changes fast (silhouettes, the box's edges, steep TF features), and a
// fixed pixel per block misses those. The candidates are every other pixel of every other row: an edge
// between two rows or columns always has candidates on one side of it (a lone pixel at an odd column and
// row has none and is missed), at a quarter of the reads, which dominate the search's cost on lavapipe.
// They are texel fetches (FRAME_TEXELS) where the frame fits a texel buffer: lavapipe loads a storage
// buffer at per-lane indices lane by lane, a texel buffer in one gather. A frame of more pixels than the
// device's texel buffers hold (16384^2 is twice lavapipe's 128 M) is read from the storage buffer.
// The last block of a row or column reaches to the image's edge, so every pixel can be chosen. Ties go
// to the first candidate in row order.
//
// The search is a loop (side 0 outside the contrast probe: no iteration), not an if: lavapipe
// runs both sides of an if for every lane, a loop no one enters costs only its test.
// Needs, declared before inclusion: MarchParams p and the buffer output_pixels.
#ifndef VOLCAST_PROBE_PIXEL_GLSL
#define VOLCAST_PROBE_PIXEL_GLSL

layout(constant_id = VC_SPEC_FRAME_TEXELS) const bool FRAME_TEXELS = false;
layout(std430, binding = VC_BINDING_FRAME_PIXELS) readonly buffer FramePixels { vec4 frame_pixels[]; };
layout(binding = VC_BINDING_FRAME_TEXELS) uniform samplerBuffer frame_texels;

vec4 frame_pixel(uvec2 q) {
    uint i = q.y * p.image.x + q.x;
    if (FRAME_TEXELS) return texelFetch(frame_texels, int(i));
    return frame_pixels[i];
}

// How far pixel q's colour is from its four neighbours' (clamped at the image's edge), the largest over RGBA.
float contrast_at(uvec2 q) {
    vec4 c = frame_pixel(q);
    uvec2 lo = uvec2(max(ivec2(q) - 1, ivec2(0))), hi = min(q + 1u, p.image.xy - 1u);
    vec4 d = max(max(abs(c - frame_pixel(uvec2(lo.x, q.y))), abs(c - frame_pixel(uvec2(hi.x, q.y)))),
                 max(abs(c - frame_pixel(uvec2(q.x, lo.y))), abs(c - frame_pixel(uvec2(q.x, hi.y)))));
    return max(max(d.x, d.y), max(d.z, d.w));
}

// The contrast of the pixel chosen (the contrast probe), else -1.
float chosen_contrast = -1.0;

// `pixel`: the invocation's place in its grid (in the image); the contrast probe's choice in its block.
uvec2 probe_pixel(uvec2 pixel) {
    uint side = in_contrast_probe ? p.contrast.x : 0u;
    uvec2 grid = (p.image.xy - grid_spacing.y + grid_spacing.x - 1u) / grid_spacing.x;
    uvec2 block_lo = grid_id * side;
    uvec2 block_hi = mix(min(block_lo + side, p.image.xy), p.image.xy, equal(grid_id + 1u, grid));
    if (side == 0u) block_hi = block_lo;   // not the contrast probe: no iteration
    for (uint y = block_lo.y; y < block_hi.y; y += 2u)
        for (uint x = block_lo.x; x < block_hi.x; x += 2u) {
            float c = contrast_at(uvec2(x, y));
            if (c > chosen_contrast) {
                chosen_contrast = c;
                pixel = uvec2(x, y);
            }
        }
    return pixel;
}

// The contrast probe writes, after both grids' colours, each invocation's pixel (as bits) and its contrast.
void note_probe_pixel(uvec2 pixel) {
    if (in_contrast_probe)
        output_pixels[p.contrast.w + grid_local_index()] =
            vec4(uintBitsToFloat(pixel.x), uintBitsToFloat(pixel.y), chosen_contrast, 0.0);
}

#endif
