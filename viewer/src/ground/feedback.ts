// Test mode: run the surface shader's evaluation (patchEval.glsl.ts) through WebGL2
// transform feedback and read the positions back, so tests compare the GPU surface
// with palooza.subdiv on the CPU.
import { TEXTURE_WIDTH, patchEvalGlsl } from "./patchEval.glsl";
import { packTexels } from "./patchTextures";

const vertexShader = `#version 300 es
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

function compile(gl: WebGL2RenderingContext): WebGLProgram {
  const program = gl.createProgram()!;
  for (const [type, source] of [[gl.VERTEX_SHADER, vertexShader], [gl.FRAGMENT_SHADER, fragmentShader]] as const) {
    const shader = gl.createShader(type)!;
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader) ?? "");
    gl.attachShader(program, shader);
  }
  gl.transformFeedbackVaryings(program, ["outPosition", "outST"], gl.INTERLEAVED_ATTRIBS);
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
 * Evaluate grid vertices in a separate WebGL2 context; returns 5 floats per vertex:
 * the position and the local (s, t) the shader used.
 */
export function evaluateGrid(cvPoints: Float32Array, cvIndices: Int32Array, q: GridQuery): Float32Array {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) throw new Error("WebGL2 is not available");
  const program = compile(gl);
  gl.useProgram(program);
  texture(gl, 0, packTexels(cvPoints, 3, cvPoints.length / 3));
  texture(gl, 1, packTexels(cvIndices, 4, cvIndices.length / 4));
  gl.uniform1i(gl.getUniformLocation(program, "cvTexture"), 0);
  gl.uniform1i(gl.getUniformLocation(program, "patchTexture"), 1);
  const count = q.patch.length;
  const attributes: [string, number, number[]][] = [
    ["grid", 2, q.i.flatMap((i, k) => [i, q.j[k]])],
    ["patchIndex", 1, q.patch],
    ["tessLevel", 1, q.n],
    ["edgeLevels", 4, q.m],
  ];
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
  gl.bufferData(gl.TRANSFORM_FEEDBACK_BUFFER, 5 * 4 * count, gl.STATIC_READ);
  const feedback = gl.createTransformFeedback();
  gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, feedback);
  gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, out);
  gl.enable(gl.RASTERIZER_DISCARD);
  gl.beginTransformFeedback(gl.POINTS);
  gl.drawArrays(gl.POINTS, 0, count);
  gl.endTransformFeedback();
  gl.disable(gl.RASTERIZER_DISCARD);
  gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
  const result = new Float32Array(5 * count);
  gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, out);
  gl.getBufferSubData(gl.TRANSFORM_FEEDBACK_BUFFER, 0, result);
  gl.getExtension("WEBGL_lose_context")?.loseContext();
  return result;
}
