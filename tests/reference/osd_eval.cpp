// Reference limit-surface evaluation with OpenSubdiv 3.5 for palooza's tests and benchmark.
//
// Reads a mesh and ptex locations (text, see read_input) from stdin. Mode "eval" prints
// P, dPdu, dPdv per location: Far::TopologyRefiner::RefineAdaptive to level 10,
// Far::PatchTableFactory with Gregory-basis end caps, Far::PatchMap and
// PatchTable::EvaluateBasis (the far tutorial path). Mode "bench" times
// Far::LimitStencilTableFactory::Create and LimitStencilTable::UpdateValues +
// UpdateDerivs on the same locations and prints the best times in seconds.
#include <opensubdiv/far/stencilTableFactory.h>
#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/ptexIndices.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

using namespace OpenSubdiv;

template <typename REAL>
struct Point {
    REAL p[3];
    void Clear(void * = 0) { p[0] = p[1] = p[2] = 0; }
    void AddWithWeight(Point const &src, REAL w) {
        p[0] += w * src.p[0]; p[1] += w * src.p[1]; p[2] += w * src.p[2];
    }
};
using Vertex = Point<double>;

struct Input {
    std::string mode;
    std::vector<Vertex> points;
    std::vector<int> counts, indices, creasePairs, corners, holes;
    std::vector<float> creaseWeights, cornerWeights;
    int boundary = 2, smoothTriangles = 0, level = 10;
    std::vector<int> face;
    std::vector<double> u, v;
};

// Whitespace-separated: mode level boundary(0 none,1 edgeOnly,2 edgeAndCorner)
// smoothTriangles, then counted lists: points (x y z), faceVertexCounts,
// faceVertexIndices, crease edges (a b sharpness), corners (vertex sharpness),
// holes (face), locations (ptexface u v).
static Input read_input() {
    Input in;
    int n;
    std::cin >> in.mode >> in.level >> in.boundary >> in.smoothTriangles;
    std::cin >> n; in.points.resize(n);
    for (auto &p : in.points) std::cin >> p.p[0] >> p.p[1] >> p.p[2];
    std::cin >> n; in.counts.resize(n);
    for (auto &c : in.counts) std::cin >> c;
    std::cin >> n; in.indices.resize(n);
    for (auto &c : in.indices) std::cin >> c;
    std::cin >> n; in.creasePairs.resize(2 * n); in.creaseWeights.resize(n);
    for (int i = 0; i < n; ++i)
        std::cin >> in.creasePairs[2 * i] >> in.creasePairs[2 * i + 1] >> in.creaseWeights[i];
    std::cin >> n; in.corners.resize(n); in.cornerWeights.resize(n);
    for (int i = 0; i < n; ++i) std::cin >> in.corners[i] >> in.cornerWeights[i];
    std::cin >> n; in.holes.resize(n);
    for (auto &h : in.holes) std::cin >> h;
    std::cin >> n; in.face.resize(n); in.u.resize(n); in.v.resize(n);
    for (int i = 0; i < n; ++i) std::cin >> in.face[i] >> in.u[i] >> in.v[i];
    return in;
}

static Far::TopologyRefiner *make_refiner(Input const &in) {
    typedef Far::TopologyDescriptor Descriptor;
    Sdc::Options options;
    options.SetVtxBoundaryInterpolation(in.boundary == 0 ? Sdc::Options::VTX_BOUNDARY_NONE
                                        : in.boundary == 1 ? Sdc::Options::VTX_BOUNDARY_EDGE_ONLY
                                        : Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
    options.SetCreasingMethod(Sdc::Options::CREASE_UNIFORM);
    options.SetTriangleSubdivision(in.smoothTriangles ? Sdc::Options::TRI_SUB_SMOOTH
                                                      : Sdc::Options::TRI_SUB_CATMARK);
    Descriptor desc;
    desc.numVertices = (int)in.points.size();
    desc.numFaces = (int)in.counts.size();
    desc.numVertsPerFace = in.counts.data();
    desc.vertIndicesPerFace = in.indices.data();
    desc.numCreases = (int)in.creaseWeights.size();
    desc.creaseVertexIndexPairs = in.creasePairs.data();
    desc.creaseWeights = in.creaseWeights.data();
    desc.numCorners = (int)in.cornerWeights.size();
    desc.cornerVertexIndices = in.corners.data();
    desc.cornerWeights = in.cornerWeights.data();
    desc.numHoles = (int)in.holes.size();
    desc.holeIndices = in.holes.data();
    return Far::TopologyRefinerFactory<Descriptor>::Create(
        desc, Far::TopologyRefinerFactory<Descriptor>::Options(Sdc::SCHEME_CATMARK, options));
}

static Far::TopologyRefiner::AdaptiveOptions adaptive_options(int level) {
    Far::TopologyRefiner::AdaptiveOptions options(level);
    options.useInfSharpPatch = true;
    return options;
}

static int evaluate(Input const &in) {
    std::unique_ptr<Far::TopologyRefiner> refiner(make_refiner(in));
    if (!refiner) return 1;
    refiner->RefineAdaptive(adaptive_options(in.level));
    Far::PatchTableFactory::Options options(in.level);
    options.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    options.useInfSharpPatch = true;
    options.SetPatchPrecision<double>();
    std::unique_ptr<Far::PatchTable const> table(Far::PatchTableFactory::Create(*refiner, options));

    int nRefined = refiner->GetNumVerticesTotal();
    std::vector<Vertex> verts(nRefined + table->GetNumLocalPoints());
    std::copy(in.points.begin(), in.points.end(), verts.begin());
    Far::PrimvarRefinerReal<double> primvar(*refiner);
    Vertex *src = verts.data();
    for (int level = 1; level < refiner->GetNumLevels(); ++level) {
        Vertex *dst = src + refiner->GetLevel(level - 1).GetNumVertices();
        primvar.Interpolate(level, src, dst);
        src = dst;
    }
    if (table->GetNumLocalPoints())
        table->GetLocalPointStencilTable<double>()->UpdateValues(verts.data(),
                                                                  verts.data() + nRefined);

    Far::PatchMap map(*table);
    double w[20], wu[20], wv[20];
    for (size_t i = 0; i < in.face.size(); ++i) {
        Far::PatchTable::PatchHandle const *h = map.FindPatch(in.face[i], in.u[i], in.v[i]);
        if (!h) { std::printf("nan nan nan nan nan nan nan nan nan\n"); continue; }
        table->EvaluateBasis(*h, in.u[i], in.v[i], w, wu, wv);
        Far::ConstIndexArray cvs = table->GetPatchVertices(*h);
        Vertex p, du, dv;
        p.Clear(); du.Clear(); dv.Clear();
        for (int k = 0; k < cvs.size(); ++k) {
            p.AddWithWeight(verts[cvs[k]], w[k]);
            du.AddWithWeight(verts[cvs[k]], wu[k]);
            dv.AddWithWeight(verts[cvs[k]], wv[k]);
        }
        std::printf("%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", p.p[0], p.p[1],
                    p.p[2], du.p[0], du.p[1], du.p[2], dv.p[0], dv.p[1], dv.p[2]);
    }
    return 0;
}

static double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// One precision of Far::LimitStencilTableFactoryReal / LimitStencilTableReal: prints
// "<name>_build <s> <name>_update <s>" (best of repeats) and the table's size.
template <typename REAL>
static void bench_precision(Input const &in, int repeats, char const *name) {
    using Factory = Far::LimitStencilTableFactoryReal<REAL>;
    // locations grouped per ptex face, as LimitStencilTableFactory takes them
    std::vector<typename Factory::LocationArray> arrays;
    std::vector<REAL> s(in.u.begin(), in.u.end()), t(in.v.begin(), in.v.end());
    for (size_t i = 0; i < in.face.size();) {
        size_t j = i;
        while (j < in.face.size() && in.face[j] == in.face[i]) ++j;
        typename Factory::LocationArray a;
        a.ptexIdx = in.face[i];
        a.numLocations = (int)(j - i);
        a.s = &s[i];
        a.t = &t[i];
        arrays.push_back(a);
        i = j;
    }
    double build = 1e30, update = 1e30;
    std::unique_ptr<Far::LimitStencilTableReal<REAL> const> table;
    for (int r = 0; r < repeats; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        std::unique_ptr<Far::TopologyRefiner> refiner(make_refiner(in));
        refiner->RefineAdaptive(adaptive_options(in.level));
        typename Factory::Options options;
        options.generate1stDerivatives = true;
        table.reset(Factory::Create(*refiner, arrays, 0, 0, options));
        build = std::min(build, seconds_since(t0));
    }
    std::vector<Point<REAL>> src(in.points.size());
    for (size_t i = 0; i < in.points.size(); ++i)
        for (int k = 0; k < 3; ++k) src[i].p[k] = (REAL)in.points[i].p[k];
    size_t n = table->GetNumStencils();
    std::vector<Point<REAL>> p(n), du(n), dv(n);
    for (int r = 0; r < repeats; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        table->UpdateValues(src.data(), p.data());
        table->UpdateDerivs(src.data(), du.data(), dv.data());
        update = std::min(update, seconds_since(t0));
    }
    std::printf("%s_build %.6f %s_update %.6f %s_check %.6g %s_stencils %zu %s_weights %zu ",
                name, build, name, update, name,
                (double)p[n / 2].p[0] + du[n / 2].p[1] + dv[n / 2].p[2], name, n, name,
                table->GetWeights().size());
}

// The benchmark: float (Far::LimitStencilTable, OpenSubdiv's default), then double.
static int bench(Input const &in, int repeats) {
    bench_precision<float>(in, repeats, "float");
    bench_precision<double>(in, repeats, "double");
    std::printf("\n");
    return 0;
}

int main(int argc, char **argv) {
    Input in = read_input();
    if (in.mode == "eval") return evaluate(in);
    if (in.mode == "bench") return bench(in, argc > 1 ? std::atoi(argv[1]) : 5);
    std::fprintf(stderr, "unknown mode %s\n", in.mode.c_str());
    return 2;
}
