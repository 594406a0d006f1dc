// OMPL RRTConnect + FCL on a mesh scene of hrrtc, described on the command
// line (bench/ompl/mesh_run.sh reads the scene file and passes it). One run
// per process (ompl::RNG::setSeed only takes effect before the first RNG
// exists). Prints one JSON line.
//
//   mesh_rrtconnect --part FILE.obj --obstacle FILE.obj X Y Z QX QY QZ QW ...
//       --bounds XMIN YMIN ZMIN XMAX YMAX ZMAX --start X Y Z QX QY QZ QW
//       --goal X Y Z QX QY QZ QW --radius R [--resolution D] [--seed N]
//       [--time-limit S] [--path-out FILE] [--name NAME]
//   mesh_rrtconnect ... --checks FILE   (time FCL on the poses in FILE, one
//                                        "x y z qx qy qz qw" per line)
//
// The metric and the check count are hrrtc's ("hrrtc" mode of
// wall_hole_rrtconnect, see README.md): distance = |dp| + r * angle, and an
// edge is checked at ceil(distance / resolution) states. Meshes are FCL
// BVHModel<OBBRSS>, FCL's default for meshes; FCL cannot grow a mesh by a
// margin, so it tests the meshes as they are.
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/SE3StateSpace.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/base/PlannerData.h>
#include <ompl/util/RandomNumbers.h>
#include <ompl/util/Console.h>
#include <fcl/fcl.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Model = fcl::BVHModel<fcl::OBBRSSd>;

class MetricSE3 : public ob::SE3StateSpace {
public:
    unsigned int validSegmentCount(const ob::State *a, const ob::State *b) const override {
        return getValidSegmentCountFactor() *
               (unsigned int)std::ceil(distance(a, b) / getLongestValidSegmentLength());
    }
};

// OBJ `v` and `f` records only (a polygon becomes a fan), as hrrtc reads them.
static std::shared_ptr<Model> loadObj(const std::string &path, size_t *count) {
    std::ifstream in(path);
    if (!in) { fprintf(stderr, "cannot read %s\n", path.c_str()); exit(2); }
    std::vector<fcl::Vector3d> v;
    std::vector<fcl::Triangle> t;
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream s(line);
        std::string kind;
        s >> kind;
        if (kind == "v") {
            double x, y, z;
            s >> x >> y >> z;
            v.emplace_back(x, y, z);
        } else if (kind == "f") {
            std::vector<int> f;
            std::string w;
            while (s >> w) {
                int i = std::stoi(w.substr(0, w.find('/')));
                f.push_back(i > 0 ? i - 1 : (int)v.size() + i);
            }
            for (size_t k = 1; k + 1 < f.size(); ++k) t.emplace_back(f[0], f[k], f[k + 1]);
        }
    }
    auto m = std::make_shared<Model>();
    m->beginModel();
    m->addSubModel(v, t);
    m->endModel();
    *count = t.size();
    return m;
}

struct Pose { double p[3], q[4]; };

static fcl::Transform3d transform(const Pose &x) {
    fcl::Transform3d t = fcl::Transform3d::Identity();
    t.translation() = fcl::Vector3d(x.p[0], x.p[1], x.p[2]);
    t.linear() = fcl::Quaterniond(x.q[3], x.q[0], x.q[1], x.q[2]).normalized().toRotationMatrix();
    return t;
}

struct Scene {
    std::shared_ptr<Model> part;
    std::vector<std::pair<std::shared_ptr<Model>, fcl::Transform3d>> obstacles;
    size_t triangles = 0;

    bool free(const fcl::Transform3d &at) const {
        fcl::CollisionRequestd req;
        for (auto &o : obstacles) {
            fcl::CollisionResultd res;
            if (fcl::collide(part.get(), at, o.first.get(), o.second, req, res) > 0) return false;
        }
        return true;
    }
};

struct Checker : ob::StateValidityChecker {
    const Scene &scene;
    mutable std::atomic<unsigned long> checks{0};
    Checker(const ob::SpaceInformationPtr &si, const Scene &s) : ob::StateValidityChecker(si), scene(s) {}
    bool isValid(const ob::State *s) const override {
        checks.fetch_add(1, std::memory_order_relaxed);
        const auto *se3 = s->as<ob::SE3StateSpace::StateType>();
        const auto &r = se3->rotation();
        Pose x{{se3->getX(), se3->getY(), se3->getZ()}, {r.x, r.y, r.z, r.w}};
        return scene.free(transform(x));
    }
};

static void setPose(ob::ScopedState<ob::SE3StateSpace> &s, const Pose &x) {
    s->setXYZ(x.p[0], x.p[1], x.p[2]);
    double n = std::sqrt(x.q[0] * x.q[0] + x.q[1] * x.q[1] + x.q[2] * x.q[2] + x.q[3] * x.q[3]);
    s->rotation().x = x.q[0] / n;
    s->rotation().y = x.q[1] / n;
    s->rotation().z = x.q[2] / n;
    s->rotation().w = x.q[3] / n;
}

int main(int argc, char **argv) {
    Scene scene;
    Pose start{}, goal{};
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0}, radius = 0, delta = 0.005, limit = 60;
    unsigned long seed = 1;
    std::string pathOut, checksFile, name = "mesh";
    auto num = [&](int &i) {
        if (++i >= argc) { fprintf(stderr, "missing a number after %s\n", argv[i - 1]); exit(2); }
        return std::stod(argv[i]);
    };
    auto pose = [&](int &i) { Pose x; for (double &c : x.p) c = num(i); for (double &c : x.q) c = num(i); return x; };
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        auto str = [&]() { if (++i >= argc) { fprintf(stderr, "%s needs a value\n", a.c_str()); exit(2); } return std::string(argv[i]); };
        if (a == "--part") { size_t n; scene.part = loadObj(str(), &n); scene.triangles += n; }
        else if (a == "--obstacle") {
            size_t n;
            auto m = loadObj(str(), &n);
            scene.triangles += n;
            scene.obstacles.emplace_back(m, transform(pose(i)));
        }
        else if (a == "--bounds") { for (double &c : lo) c = num(i); for (double &c : hi) c = num(i); }
        else if (a == "--start") start = pose(i);
        else if (a == "--goal") goal = pose(i);
        else if (a == "--radius") radius = num(i);
        else if (a == "--resolution") delta = num(i);
        else if (a == "--seed") seed = (unsigned long)num(i);
        else if (a == "--time-limit") limit = num(i);
        else if (a == "--path-out") pathOut = str();
        else if (a == "--checks") checksFile = str();
        else if (a == "--name") name = str();
        else { fprintf(stderr, "unknown option %s\n", a.c_str()); return 2; }
    }
    if (!scene.part || radius <= 0) { fprintf(stderr, "--part and --radius are required\n"); return 2; }

    if (!checksFile.empty()) {
        std::ifstream in(checksFile);
        std::vector<fcl::Transform3d> poses;
        Pose x;
        while (in >> x.p[0] >> x.p[1] >> x.p[2] >> x.q[0] >> x.q[1] >> x.q[2] >> x.q[3]) poses.push_back(transform(x));
        if (poses.empty()) { fprintf(stderr, "no poses in %s\n", checksFile.c_str()); return 2; }
        size_t free = 0, done = 0;
        auto t0 = std::chrono::steady_clock::now();
        double dt = 0;
        do {
            for (auto &p : poses) free += scene.free(p);
            done += poses.size();
            dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        } while (dt < 1.0);
        printf("{\"name\":\"%s\",\"checker\":\"fcl-0.7-obbrss\",\"configurations\":%zu,\"triangles\":%zu,"
               "\"checks_per_s\":%.6g,\"free_fraction\":%.4f}\n",
               name.c_str(), poses.size(), scene.triangles, done / dt, (double)free / done);
        return 0;
    }

    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    ompl::RNG::setSeed(seed);
    auto space = std::make_shared<MetricSE3>();
    ob::RealVectorBounds bounds(3);
    for (int k = 0; k < 3; ++k) { bounds.setLow(k, lo[k]); bounds.setHigh(k, hi[k]); }
    space->setBounds(bounds);
    // SO3StateSpace::distance is the half angle, so weight 2r gives r * angle.
    space->setSubspaceWeight(1, 2 * radius);
    space->setLongestValidSegmentFraction(delta / space->getMaximumExtent());
    auto si = std::make_shared<ob::SpaceInformation>(space);
    auto checker = std::make_shared<Checker>(si, scene);
    si->setStateValidityChecker(checker);
    si->setup();
    ob::ScopedState<ob::SE3StateSpace> s(space), g(space);
    setPose(s, start);
    setPose(g, goal);
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    pdef->setStartAndGoalStates(s, g);
    auto planner = std::make_shared<og::RRTConnect>(si);
    planner->setProblemDefinition(pdef);
    planner->setup();
    checker->checks = 0;
    auto t0 = std::chrono::steady_clock::now();
    ob::PlannerStatus st = planner->solve(ob::timedPlannerTerminationCondition(limit));
    double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    bool solved = st == ob::PlannerStatus::EXACT_SOLUTION;
    ob::PlannerData pd(si);
    planner->getPlannerData(pd);
    size_t waypoints = 0;
    if (solved) {
        auto *path = pdef->getSolutionPath()->as<og::PathGeometric>();
        waypoints = path->getStateCount();
        if (!pathOut.empty()) {
            FILE *f = fopen(pathOut.c_str(), "w");
            if (!f) { fprintf(stderr, "cannot write %s\n", pathOut.c_str()); return 2; }
            fprintf(f, "[");
            for (size_t k = 0; k < waypoints; ++k) {
                const auto *x = path->getState(k)->as<ob::SE3StateSpace::StateType>();
                const auto &r = x->rotation();
                fprintf(f, "%s\n  {\"position\": [%.9g, %.9g, %.9g], \"orientation\": [%.9g, %.9g, %.9g, %.9g]}",
                        k ? "," : "", x->getX(), x->getY(), x->getZ(), r.x, r.y, r.z, r.w);
            }
            fprintf(f, "\n]\n");
            fclose(f);
        }
    }
    printf("{\"planner\":\"ompl-rrtconnect\",\"scene\":\"%s\",\"seed\":%lu,\"solved\":%s,\"status\":\"%s\","
           "\"time_s\":%.6f,\"state_checks\":%lu,\"tree_vertices\":%u,\"waypoints\":%zu,\"range\":%.6f,"
           "\"longest_valid_segment\":%.6f}\n",
           name.c_str(), seed, solved ? "true" : "false", st.asString().c_str(), secs, checker->checks.load(),
           pd.numVertices(), waypoints, planner->getRange(), space->getLongestValidSegmentLength());
    return 0;
}
