// Test mode: run the surface shader's evaluation (patchEval.glsl.ts) and its levels
// (lod.glsl.ts) through WebGL2 transform feedback and read them back, so tests compare
// the GPU surface with palooza.subdiv on the CPU and the GPU levels with lod.ts's.
import { lodGlsl } from "./lod.glsl";
import { MAX_LEVEL } from "./lod";
import { TEXTURE_WIDTH, patchEvalGlsl } from "./patchEval.glsl";
import { packTexels } from "./patchTextures";

const gridShader = `#version 300 es
precision highp float;
precision highp int;
${patchEvalGlsl}
in vec2 grid;
in float patchIndex;
in float tessLevel;
in vec4 edgeLevels;
out vec3 outPosition;
out vec2 outST;
void main() {
  outST = gridST(ivec2(grid), int(tessLevel), ivec4(edgeLevels));
  vec3 dPds, dPdt;
  evalPatch(int(patchIndex), outST, outPosition, dPds, dPdt);
  gl_Position = vec4(0.0);
}
`;
const levelShader = `#version 300 es
precision highp float;
precision highp int;
${patchEvalGlsl}
${lodGlsl}
in float slot;
out float outLevel;
out vec4 outEdges;
void main() {
  int n;
  ivec4 m;
  patchLevels(int(slot), ${MAX_LEVEL}, n, m);
  outLevel = float(n);
  outEdges = vec4(m);
  gl_Position = vec4(0.0);
}
`;
const fragmentShader = `#version 300 es
precision highp float;
out vec4 color;
void main() { color = vec4(1.0); }
`;

/** Grid vertices to evaluate: vertex (i, j) of patch `patch` drawn at level n with edge levels m. */
export interface GridQuery {
  patch: number[];
  i: number[];
  j: number[];
  n: number[];
  /** 4 edge levels per vertex (t=0, s=1, t=1, s=0). */
  m: number[];
}

/** The levels' uniforms (lod.glsl.ts) for a query. */
export interface LevelQuery {
  eye: number[];
  forward: number[];
  near: number;
  scale: number;
  stitch: boolean;
}

function compile(gl: WebGL2RenderingContext, vertexShader: string, varyings: string[]): WebGLProgram {
  const program = gl.createProgram()!;
  for (const [type, source] of [[gl.VERTEX_SHADER, vertexShader], [gl.FRAGMENT_SHADER, fragmentShader]] as const) {
    const shader = gl.createShader(type)!;
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader) ?? "");
    gl.attachShader(program, shader);
  }
  gl.transformFeedbackVaryings(program, varyings, gl.INTERLEAVED_ATTRIBS);
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program) ?? "");
  return program;
}

function texture(gl: WebGL2RenderingContext, unit: number, data: Float32Array): WebGLTexture {
  const tex = gl.createTexture()!;
  gl.activeTexture(gl.TEXTURE0 + unit);
  gl.bindTexture(gl.TEXTURE_2D, tex);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA32F, TEXTURE_WIDTH, data.length / (4 * TEXTURE_WIDTH), 0,
    gl.RGBA, gl.FLOAT, data);
  return tex;
}

/**
 * Run `vertexShader` once per point in a separate WebGL2 context, with `textures`
 * (sampler name, RGBA float texels) bound, `uniforms` set and `attributes` (name, size,
 * values) as inputs; returns `floats` output floats per point.
 */
function runFeedback(vertexShader: string, varyings: string[], textures: [string, Float32Array][],
  uniforms: (gl: WebGL2RenderingContext, program: WebGLProgram) => void,
  attributes: [string, number, number[]][], count: number, floats: number): Float32Array {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) throw new Error("WebGL2 is not available");
  const program = compile(gl, vertexShader, varyings);
  gl.useProgram(program);
  textures.forEach(([name, data], unit) => {
    texture(gl, unit, data);
    gl.uniform1i(gl.getUniformLocation(program, name), unit);
  });
  uniforms(gl, program);
  const vao = gl.createVertexArray();
  gl.bindVertexArray(vao);
  for (const [name, size, values] of attributes) {
    const loc = gl.getAttribLocation(program, name);
    gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(values), gl.STATIC_DRAW);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
  }
  const out = gl.createBuffer();
  gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, out);
  gl.bufferData(gl.TRANSFORM_FEEDBACK_BUFFER, floats * 4 * count, gl.STATIC_READ);
  const feedback = gl.createTransformFeedback();
  gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, feedback);
  gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, out);
  gl.enable(gl.RASTERIZER_DISCARD);
  gl.beginTransformFeedback(gl.POINTS);
  gl.drawArrays(gl.POINTS, 0, count);
  gl.endTransformFeedback();
  gl.disable(gl.RASTERIZER_DISCARD);
  gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
  const result = new Float32Array(floats * count);
  gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, out);
  gl.getBufferSubData(gl.TRANSFORM_FEEDBACK_BUFFER, 0, result);
  gl.getExtension("WEBGL_lose_context")?.loseContext();
  return result;
}

/**
 * Evaluate grid vertices; returns 5 floats per vertex: the position and the local (s, t)
 * the shader used.
 */
export function evaluateGrid(cvPoints: Float32Array, cvIndices: Int32Array, q: GridQuery): Float32Array {
  return runFeedback(gridShader, ["outPosition", "outST"],
    [["cvTexture", packTexels(cvPoints, 3, cvPoints.length / 3)],
      ["patchTexture", packTexels(cvIndices, 4, cvIndices.length / 4)]],
    () => undefined,
    [["grid", 2, q.i.flatMap((i, k) => [i, q.j[k]])], ["patchIndex", 1, q.patch], ["tessLevel", 1, q.n],
      ["edgeLevels", 4, q.m]],
    q.patch.length, 5);
}

/**
 * The shader's levels of the patches in `slots` from the ground's level and key texels;
 * returns 5 floats per slot: the grid level and the four edge levels.
 */
export function evaluateLevels(levelTexels: Float32Array, keyTexels: Float32Array, slots: number[],
  q: LevelQuery): Float32Array {
  return runFeedback(levelShader, ["outLevel", "outEdges"],
    [["levelTexture", levelTexels], ["keyTexture", keyTexels]],
    (gl, program) => {
      const at = (name: string) => gl.getUniformLocation(program, name);
      gl.uniform3fv(at("lodEye"), q.eye);
      gl.uniform3fv(at("lodForward"), q.forward);
      gl.uniform1f(at("lodNear"), q.near);
      gl.uniform1f(at("lodScale"), q.scale);
      gl.uniform1i(at("stitchEdges"), q.stitch ? 1 : 0);
      gl.uniform1i(at("forcedLevel"), 0);
    },
    [["slot", 1, slots]], slots.length, 5);
}
