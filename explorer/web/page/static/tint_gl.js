// Lighting Explorer: the colour changes of static/tint.js composed with WebGL2, on a GPU.
//
// The same maths as tint.js, written as shaders: E = Σ_t W_t·C_t per pixel, the display mapping
// of Frame.to_uint8 (explorer/renderer/frame.py), the magenta of clipped pixels and the |Δ| heat
// map (explorer/export/compose.py).  The weights W go to the GPU once per geometry (`load`:
// textures); a colour change uploads only the term colours C (uniforms).  Each picture is drawn
// in one hidden canvas, which tint.js copies into the view's own canvas (drawImage), so both paths
// paint the same 2D canvases and tint.js stays the 2D path when this one cannot run or when no GPU
// draws it (`create` says why not).
//
// The textures (texel row y is the frame's row y, top first; only the last pass, into the canvas
// whose rows GL counts from the bottom, turns it over):
//   index   R32I     width × height    pixel → j, its place among the covered pixels (−1: background)
//   W       R32F     K × rows × terms  W_t of covered pixel j at texel (j mod K, j div K), layer t; a view's
//   E       RGBA32F  width × height    a view's E (R, G, B)
//   D       RGBA32F  width × height    |E_a − E_b|, the largest over R, G, B
//   levels  RGBA32F  ⌈width/8⌉ … 1×1   the largest value of 8 × 8 texels of the level below: the
//                                      white point max over the covered pixels, and |Δ|'s largest
// Nothing of the lighting is computed here either: every cosine, lobe and attenuation is in W.
(function () {
  "use strict";
  const K = 2048;                // the W textures' width (WebGL2 guarantees 2048)
  const MAX_TERMS = 32;          // C's uniform array: E_a and three terms per light fit many times
  const BLOCK = 8;               // a reduction pass takes the largest of 8 × 8 texels
  const MODES = ["clamp", "srgb", "tonemap", "tonemap-srgb", "exposure"];   // frame.DISPLAYS
  // WebGL drawn on the CPU (Chromium's SwiftShader, Mesa's llvmpipe, Windows' WARP) is several times
  // slower here than tint.js's loops over the covered pixels alone: only a GPU is worth it
  const SOFTWARE = /swiftshader|llvmpipe|softpipe|lavapipe|software|basic render/i;

  const VERTEX = `#version 300 es
  void main() {                  // one triangle over the whole viewport, no vertex buffer
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(2.0 * p - 1.0, 0.0, 1.0);
  }`;

  const head = (c) => `#version 300 es
  precision highp float; precision highp int;
  precision highp sampler2D; precision highp isampler2D; precision highp sampler2DArray;
  #define K ${K}
  #define MAX_TERMS ${MAX_TERMS}
  #define BLOCK ${BLOCK}
  #define EXPOSURE_WHITE ${c.EXPOSURE_WHITE.toFixed(6)}
  #define SRGB_THRESHOLD ${c.SRGB.threshold.toFixed(9)}
  #define SRGB_SLOPE ${c.SRGB.slope.toFixed(6)}
  #define SRGB_GAMMA ${c.SRGB.gamma.toFixed(6)}
  #define SRGB_OFFSET ${c.SRGB.offset.toFixed(6)}
  ${MODES.map((m, i) => `#define ${m.replace("-", "_").toUpperCase()} ${i}`).join("\n")}
  ivec2 framePixel(sampler2D image) {   // this fragment's frame pixel (col, row), row 0 at the top
    return ivec2(int(gl_FragCoord.x), textureSize(image, 0).y - 1 - int(gl_FragCoord.y));
  }
  `;

  const RADIANCE = `
  uniform highp isampler2D index;
  uniform sampler2DArray W;
  uniform vec3 C[MAX_TERMS];
  uniform int terms;
  out vec4 E;
  void main() {                  // E = Σ_t W_t·C_t on the covered pixels (tint.js radiance)
    int j = texelFetch(index, ivec2(gl_FragCoord.xy), 0).r;
    vec3 e = vec3(0.0);
    if (j >= 0) {
      ivec2 q = ivec2(j % K, j / K);
      for (int t = 0; t < terms; t++) e += texelFetch(W, ivec3(q, t), 0).r * C[t];
    }
    E = vec4(e, 1.0);
  }`;

  const LARGEST = `
  uniform sampler2D level;       // the level below (E, D or a smaller level)
  out vec4 largest;
  void main() {                  // the largest R, G or B of the BLOCK × BLOCK texels under this one
    ivec2 size = textureSize(level, 0), p = BLOCK * ivec2(gl_FragCoord.xy);
    float m = 0.0;               // (E ≥ 0, |Δ| ≥ 0)
    for (int y = 0; y < BLOCK; y++) for (int x = 0; x < BLOCK; x++) {
      ivec2 q = p + ivec2(x, y);
      if (q.x < size.x && q.y < size.y) {
        vec3 v = texelFetch(level, q, 0).rgb;
        m = max(m, max(v.r, max(v.g, v.b)));
      }
    }
    largest = vec4(m);
  }`;

  const DISPLAY = `
  uniform sampler2D E;
  uniform sampler2D white;       // 1 × 1: the largest covered value of E
  uniform int mode;              // CLAMP, SRGB, TONEMAP, TONEMAP_SRGB, EXPOSURE
  uniform bool mark;             // mark clipped pixels (a display that clips, tint.js decides)
  uniform vec3 clip;             // their colour, 8-bit codes
  out vec4 pixel;
  // the display mappings of Frame.to_uint8 for one channel: linear E → an 8-bit code (tint.js)
  float round8(float x) { return floor(255.0 * x + 0.5); }           // Math.round(255·x), x ≥ 0
  float clampCode(float x) { return x >= 1.0 ? 255.0 : x > 0.0 ? round8(x) : 0.0; }
  float srgbCode(float x) {      // frame.srgb_encode, then the code
    return x >= 1.0 ? 255.0 : x > 0.0 ? round8(x <= SRGB_THRESHOLD ? SRGB_SLOPE * x
      : (1.0 + SRGB_OFFSET) * pow(x, 1.0 / SRGB_GAMMA) - SRGB_OFFSET) : 0.0;
  }
  float reinhardValue(float w2, float x) { return x > 0.0 ? x * (1.0 + x / w2) / (1.0 + x) : 0.0; }
  float code(float x, float w2) {                                      // Frame.to_uint8
    if (mode == SRGB) return srgbCode(x);
    if (mode == TONEMAP || mode == EXPOSURE) return clampCode(reinhardValue(w2, x));
    if (mode == TONEMAP_SRGB) return srgbCode(reinhardValue(w2, x));
    return clampCode(x);
  }
  void main() {
    vec3 e = texelFetch(E, framePixel(E), 0).rgb;
    // W = max(1, the largest covered value) (frame.white_point), or exposure's fixed W = 4
    float w = mode == EXPOSURE ? EXPOSURE_WHITE : max(1.0, texelFetch(white, ivec2(0), 0).r);
    vec3 c = mark && any(greaterThan(e, vec3(1.0))) ? clip
      : vec3(code(e.r, w * w), code(e.g, w * w), code(e.b, w * w));
    pixel = vec4(c / 255.0, 1.0);
  }`;

  const DIFFERENCE = `
  uniform sampler2D Ea;
  uniform sampler2D Eb;
  out vec4 D;
  void main() {                  // |a − b|, the largest over R, G, B (compose.difference)
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 d = abs(texelFetch(Ea, p, 0).rgb - texelFetch(Eb, p, 0).rgb);
    D = vec4(vec3(max(d.r, max(d.g, d.b))), 1.0);
  }`;

  const HEAT = `
  uniform sampler2D D;
  uniform highp isampler2D index;
  uniform sampler2D table;       // 256 × 1: the heat map's colours
  uniform sampler2D largest;     // 1 × 1: the largest |Δ|
  out vec4 pixel;
  float niceScale(float x) {     // compose.nice_scale: the smallest 1, 2, 2.5, 5 × 10^k ≥ x (tint.js)
    if (!(x > 0.0) || isinf(x)) return 0.01;
    float power = exp2(floor(log2(x) / log2(10.0)) * log2(10.0));   // 10^⌊log10 x⌋, then made sure
    if (power > x) power /= 10.0;
    if (10.0 * power <= x) power *= 10.0;
    float m[4] = float[4](1.0, 2.0, 2.5, 5.0);
    for (int i = 0; i < 4; i++) if (m[i] * power >= x) return m[i] * power;
    return 10.0 * power;
  }
  void main() {                  // |Δ| through the colour table, the background black (tint.js heat)
    ivec2 p = framePixel(D);
    if (texelFetch(index, p, 0).r < 0) { pixel = vec4(0.0, 0.0, 0.0, 1.0); return; }
    float top = niceScale(texelFetch(largest, ivec2(0), 0).r);
    int k = int(clamp(floor(texelFetch(D, p, 0).r / top * 255.0 + 0.5), 0.0, 255.0));
    pixel = vec4(texelFetch(table, ivec2(k, 0), 0).rgb, 1.0);
  }`;

  function rendererName(gl) {    // the driver's name for what draws (the GPU's, or a software one)
    const info = gl.getExtension("WEBGL_debug_renderer_info");
    return String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
  }

  function program(gl, header, source) {
    const stages = [[gl.VERTEX_SHADER, VERTEX], [gl.FRAGMENT_SHADER, header + source]];
    const p = gl.createProgram();
    for (const [type, text] of stages) {
      const s = gl.createShader(type);
      gl.shaderSource(s, text);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS) && !gl.isContextLost()) {
        throw new Error("a shader did not compile: " + gl.getShaderInfoLog(s));
      }
      gl.attachShader(p, s);
    }
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) {
      throw new Error("a shader program did not link: " + gl.getProgramInfoLog(p));
    }
    const n = gl.getProgramParameter(p, gl.ACTIVE_UNIFORMS), where = {};
    for (let i = 0; i < n; i++) {
      const name = gl.getActiveUniform(p, i).name.replace("[0]", "");
      where[name] = gl.getUniformLocation(p, name);
    }
    return { p, where };
  }

  function texture(gl, target = gl.TEXTURE_2D) {
    const t = gl.createTexture();
    gl.bindTexture(target, t);
    gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl.NEAREST);   // texelFetch only: complete
    gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    gl.texParameteri(target, gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE);
    gl.texParameteri(target, gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE);
    return t;
  }

  function target(gl, width, height) {      // an RGBA32F texture to draw into
    const tex = texture(gl);
    gl.texStorage2D(gl.TEXTURE_2D, 1, gl.RGBA32F, width, height);
    const fb = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, tex, 0);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE && !gl.isContextLost()) {
      throw new Error("cannot draw into a float texture");
    }
    return { tex, fb, width, height };
  }

  function weights(gl, v, count) {          // one view's W: layer t holds W_t of the covered pixels
    const rows = Math.max(1, Math.ceil(count / K)), full = Math.floor(count / K), rest = count - full * K;
    const tex = texture(gl, gl.TEXTURE_2D_ARRAY);
    gl.texStorage3D(gl.TEXTURE_2D_ARRAY, 1, gl.R32F, K, rows, Math.max(1, v.terms));
    for (let t = 0; t < v.terms; t++) {     // v.w is W term by term: W_t is v.w[t·count …]
      if (full) gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, 0, t, K, full, 1, gl.RED, gl.FLOAT, v.w, t * count);
      if (rest) gl.texSubImage3D(gl.TEXTURE_2D_ARRAY, 0, 0, full, t, rest, 1, 1, gl.RED, gl.FLOAT,
                                 v.w, t * count + full * K);
    }
    return tex;
  }

  // create({SRGB, EXPOSURE_WHITE}, onLost): the composer, or an Error saying why not
  function create(constants, onLost) {
    const canvas = document.createElement("canvas");
    const gl = canvas.getContext("webgl2", { alpha: false, antialias: false, depth: false, stencil: false,
                                             premultipliedAlpha: false, preserveDrawingBuffer: false });
    if (!gl) throw new Error("the page got no WebGL2 context");
    const renderer = rendererName(gl);
    if (SOFTWARE.test(renderer)) throw new Error(`WebGL2 is drawn on the CPU here (${renderer})`);
    if (!gl.getExtension("EXT_color_buffer_float")) throw new Error("WebGL2 cannot draw into float textures");
    const header = head(constants);
    const programs = { radiance: program(gl, header, RADIANCE), largest: program(gl, header, LARGEST),
                       display: program(gl, header, DISPLAY), difference: program(gl, header, DIFFERENCE),
                       heat: program(gl, header, HEAT) };
    canvas.addEventListener("webglcontextlost", (event) => {
      event.preventDefault();
      onLost("the WebGL2 context was lost");
    });
    gl.bindVertexArray(gl.createVertexArray());
    let g = null;              // what one geometry holds on the GPU (load)

    function use(name, fb, width, height, textures, values = {}) {   // bind, set, draw one pass
      const { p, where } = programs[name];
      gl.useProgram(p);
      gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
      gl.viewport(0, 0, width, height);
      Object.entries(textures).forEach(([key, [kind, tex]], unit) => {
        gl.activeTexture(gl.TEXTURE0 + unit);
        gl.bindTexture(kind, tex);
        gl.uniform1i(where[key], unit);
      });
      for (const [key, [set, ...value]] of Object.entries(values)) gl[set](where[key], ...value);
      gl.drawArrays(gl.TRIANGLES, 0, 3);
    }

    function largest(source) {  // the reduction, level by level down to 1 × 1: its last level
      let below = source;
      for (const level of g.levels) {
        use("largest", level.fb, level.width, level.height, { level: [gl.TEXTURE_2D, below.tex] });
        below = level;
      }
      return below;
    }

    function free() {
      if (!g) return;
      for (const tex of [g.index, g.table, ...Object.values(g.W)]) gl.deleteTexture(tex);
      for (const t of [...Object.values(g.E), g.D, ...g.levels]) { gl.deleteTexture(t.tex); gl.deleteFramebuffer(t.fb); }
      g = null;
    }

    function load(held) {       // once per geometry: the index map, every view's W, the colour table
      free();
      const { width, height, covered } = held, n = width * height;
      const map = new Int32Array(n).fill(-1);
      for (let j = 0; j < covered.length; j++) map[covered[j]] = j;
      gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
      const index = texture(gl);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.R32I, width, height, 0, gl.RED_INTEGER, gl.INT, map);
      const table = texture(gl);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGB8, 256, 1, 0, gl.RGB, gl.UNSIGNED_BYTE, held.heat);
      const W = {}, E = {}, levels = [];
      for (const [slot, v] of Object.entries(held.views)) {
        if (v.terms > MAX_TERMS) throw new Error(`${v.terms} terms, the shader holds ${MAX_TERMS}`);
        W[slot] = weights(gl, v, covered.length);
        E[slot] = target(gl, width, height);
      }
      let w = width, h = height;
      do { w = Math.ceil(w / BLOCK); h = Math.ceil(h / BLOCK); levels.push(target(gl, w, h)); } while (w > 1 || h > 1);
      g = { held, width, height, index, table, W, E, D: target(gl, width, height), levels,
            terms: Object.fromEntries(Object.entries(held.views).map(([s, v]) => [s, v.terms])) };
      canvas.width = width; canvas.height = height;
      if (gl.drawingBufferWidth !== width || gl.drawingBufferHeight !== height) {
        throw new Error(`the page's WebGL2 cannot draw ${width} × ${height} pixels`);
      }
    }

    function alive(held) {
      if (gl.isContextLost()) throw new Error("the WebGL2 context was lost");
      if (!g || g.held !== held) load(held);
    }

    function view(held, slot, colors, mode, mark) {   // one view: E, the white point, the display
      alive(held);
      const C = new Float32Array(3 * MAX_TERMS);
      C.set(colors.slice(0, 3 * MAX_TERMS));
      use("radiance", g.E[slot].fb, g.width, g.height,
          { index: [gl.TEXTURE_2D, g.index], W: [gl.TEXTURE_2D_ARRAY, g.W[slot]] },
          { C: ["uniform3fv", C], terms: ["uniform1i", g.terms[slot]] });
      const white = mode === "tonemap" || mode === "tonemap-srgb" ? largest(g.E[slot]) : g.levels.at(-1);
      use("display", null, g.width, g.height,
          { E: [gl.TEXTURE_2D, g.E[slot].tex], white: [gl.TEXTURE_2D, white.tex] },
          { mode: ["uniform1i", MODES.indexOf(mode)], mark: ["uniform1i", mark ? 1 : 0],
            clip: ["uniform3f", ...held.clip] });
      return canvas;
    }

    function heat(held, a, b) {  // the |Δ| view of the views a and b just drawn by `view`
      alive(held);
      use("difference", g.D.fb, g.width, g.height,
          { Ea: [gl.TEXTURE_2D, g.E[a].tex], Eb: [gl.TEXTURE_2D, g.E[b].tex] });
      const top = largest(g.D);
      use("heat", null, g.width, g.height,
          { D: [gl.TEXTURE_2D, g.D.tex], index: [gl.TEXTURE_2D, g.index], table: [gl.TEXTURE_2D, g.table],
            largest: [gl.TEXTURE_2D, top.tex] });
      return canvas;
    }

    return { load, view, heat };
  }

  window.explorerTintGL = { create };
})();
