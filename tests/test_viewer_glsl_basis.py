"""The viewer's GLSL copy of the B-spline basis is palooza.subdiv.basis's: the shader
source of viewer/src/ground/patchEval.glsl.ts, compiled and run in headless Chromium
(WebGL2 transform feedback), against :func:`palooza.subdiv.basis.bspline_basis`."""

import re
from pathlib import Path

import numpy as np
import pytest
from viewer_support import browser

from palooza.subdiv.basis import bspline_basis

PATCH_EVAL = Path(__file__).parents[1] / "viewer" / "src" / "ground" / "patchEval.glsl.ts"

# Runs bsplineBasis(t) for every vertex and captures its weights (transform feedback).
RUN_BASIS = """
([common, t]) => {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) throw new Error("no WebGL2");
  const shader = (type, source) => {
    const s = gl.createShader(type);
    gl.shaderSource(s, source);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
    return s;
  };
  const program = gl.createProgram();
  gl.attachShader(program, shader(gl.VERTEX_SHADER, `#version 300 es
precision highp float;
precision highp int;
${common}
in float param;
out vec4 weight;
out vec4 slope;
void main() {
  bsplineBasis(param, weight, slope);
  gl_Position = vec4(0.0);
}`));
  gl.attachShader(program, shader(gl.FRAGMENT_SHADER, `#version 300 es
precision highp float;
out vec4 colour;
void main() { colour = vec4(0.0); }`));
  gl.transformFeedbackVaryings(program, ["weight", "slope"], gl.INTERLEAVED_ATTRIBS);
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) {
    throw new Error(gl.getProgramInfoLog(program));
  }
  gl.useProgram(program);
  const input = gl.createBuffer();
  gl.bindBuffer(gl.ARRAY_BUFFER, input);
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(t), gl.STATIC_DRAW);
  const location = gl.getAttribLocation(program, "param");
  gl.enableVertexAttribArray(location);
  gl.vertexAttribPointer(location, 1, gl.FLOAT, false, 0, 0);
  const output = gl.createBuffer();
  gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, output);
  gl.bufferData(gl.TRANSFORM_FEEDBACK_BUFFER, t.length * 8 * 4, gl.STREAM_READ);
  gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, output);
  gl.enable(gl.RASTERIZER_DISCARD);
  gl.beginTransformFeedback(gl.POINTS);
  gl.drawArrays(gl.POINTS, 0, t.length);
  gl.endTransformFeedback();
  const result = new Float32Array(t.length * 8);
  gl.getBufferSubData(gl.TRANSFORM_FEEDBACK_BUFFER, 0, result);
  return Array.from(result);
}
"""


def shader_source(ts_path=PATCH_EVAL):
    """The GLSL of ``patchEvalGlsl`` in the TypeScript module, its ``${...}`` constants
    replaced by their values in the same module."""
    text = ts_path.read_text()
    glsl = re.search(r"patchEvalGlsl = /\* glsl \*/ `(.*?)`;", text, re.S).group(1)
    constants = dict(re.findall(r"export const (\w+) = (\d+);", text))
    return re.sub(r"\$\{(\w+)\}", lambda m: constants[m.group(1)], glsl)


def glsl_bspline_basis(page, common, t):
    """(w, dw), each (n, 4) float32, of the GLSL ``bsplineBasis`` at parameters t."""
    out = np.array(page.evaluate(RUN_BASIS, [common, np.asarray(t).tolist()]))
    out = out.reshape(len(t), 2, 4)
    return out[:, 0], out[:, 1]


@pytest.fixture(scope="module")
def page():
    with browser() as chromium:
        p = chromium.new_page()
        yield p
        p.close()


def test_glsl_bspline_basis_matches_basis_py_to_float32_rounding(page):
    t = np.concatenate([np.linspace(0.0, 1.0, 65), [1e-4, 1 - 1e-4, 1 / 3]])
    gpu = glsl_bspline_basis(page, shader_source(), t)
    cpu = bspline_basis(t.astype(np.float32))
    for g, c in zip(gpu, cpu, strict=True):
        np.testing.assert_allclose(g, c, rtol=0, atol=1e-6)


def test_the_check_sees_a_wrong_coefficient_in_the_glsl(page):
    common = shader_source().replace("3.0 * t3 - 6.0 * t2 + 4.0", "3.0 * t3 - 6.0 * t2 + 4.01")
    assert common != shader_source()
    w, _ = glsl_bspline_basis(page, common, np.array([0.5]))
    assert np.abs(w - bspline_basis([0.5])[0]).max() > 1e-4
