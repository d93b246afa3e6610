#include <osgRelief/ReliefLODBuilder>

#include <osgRelief/HeadlessContext>
#include <osgRelief/ReliefAsset>
#include <osgRelief/ReliefImposter>
#include <osgRelief/ReliefLOD>
#include <osgRelief/Version>

#include <osg/Geode>
#include <osg/Geometry>
#include <osg/Notify>
#include <osg/PagedLOD>
#include <osg/ProxyNode>
#include <osg/Transform>
#include <osg/TriangleFunctor>
#include <osg/Texture1D>
#include <osg/Texture2D>
#include <osg/Texture2DArray>
#include <osg/Texture3D>
#include <osg/TextureCubeMap>
#include <osg/TextureRectangle>
#include <osgDB/Registry>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

namespace osgRelief {

namespace {

std::uint64_t fnv1a(const std::string& bytes, std::uint64_t h = 1469598103934665603ull)
{
    for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
    return h;
}

std::string hex(std::uint64_t k)
{
    std::ostringstream s;
    s << std::hex << std::setw(16) << std::setfill('0') << k;
    return s.str();
}

struct CountTriangles
{
    unsigned n = 0;
    void operator()(const osg::Vec3&, const osg::Vec3&, const osg::Vec3&) { ++n; }
};

// Triangles of a subgraph, every drawable counted once per path (as drawn).
class TriangleCounter : public osg::NodeVisitor
{
public:
    TriangleCounter() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    unsigned count = 0;
    void apply(osg::Drawable& d) override
    {
        osg::TriangleFunctor<CountTriangles> f;
        d.accept(f);
        count += f.n;
    }
};

bool finiteSphere(const osg::BoundingSphere& b)
{
    return b.valid() && std::isfinite(b.center().x()) && std::isfinite(b.center().y()) && std::isfinite(b.center().z()) &&
           std::isfinite(b.radius());
}

std::string nodeLabel(const osg::Node* n, const osg::Node* parent)
{
    if (!n->getName().empty()) return n->getName();
    if (parent && !parent->getName().empty()) return parent->getName();
    return std::string(n->className());
}

// One place where an object's node hangs: the parent and the child's index there.
struct Placement
{
    osg::ref_ptr<osg::Group> parent; ///< null: the object is the root
    osg::ref_ptr<osg::Node> node;    ///< the object: a node of the scene, or a transform's children grouped
    bool grouped = false;            ///< node is a new group of all of parent's children
};

// The sizes OSG's textures record once they are first applied (osg::Texture2D::apply sets
// TextureWidth and TextureHeight), which the osgb writer writes: zeroed while the key's bytes
// are written, then put back, so that a scene drawn before it is built keys as it did when read.
class TextureSizes : public osg::NodeVisitor
{
public:
    TextureSizes() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
    void apply(osg::Node& n) override
    {
        hold(n.getStateSet());
        traverse(n);
    }
    void apply(osg::Drawable& d) override { hold(d.getStateSet()); }
    ~TextureSizes() override
    {
        for (auto& [texture, size] : _held) set(texture.get(), size[0], size[1], size[2]);
    }

private:
    void hold(osg::StateSet* ss)
    {
        if (!ss) return;
        for (const osg::StateSet::AttributeList& unit : ss->getTextureAttributeList())
            for (const auto& entry : unit)
                if (auto* t = dynamic_cast<osg::Texture*>(entry.second.first.get()); t && !_held.count(t))
                {
                    _held[t] = {t->getTextureWidth(), t->getTextureHeight(), t->getTextureDepth()};
                    set(t, 0, 0, 0);
                }
    }
    static void set(osg::Texture* t, int w, int h, int d)
    {
        if (auto* t1 = dynamic_cast<osg::Texture1D*>(t)) t1->setTextureWidth(w);
        else if (auto* t2 = dynamic_cast<osg::Texture2D*>(t)) t2->setTextureSize(w, h);
        else if (auto* a = dynamic_cast<osg::Texture2DArray*>(t)) a->setTextureSize(w, h, d);
        else if (auto* t3 = dynamic_cast<osg::Texture3D*>(t)) t3->setTextureSize(w, h, d);
        else if (auto* r = dynamic_cast<osg::TextureRectangle*>(t)) r->setTextureSize(w, h);
        else if (auto* c = dynamic_cast<osg::TextureCubeMap*>(t)) c->setTextureSize(w, h);
    }
    std::map<osg::ref_ptr<osg::Texture>, std::array<int, 3>> _held;
};
}

std::string ReliefLODBuilderReport::text() const
{
    std::ostringstream s;
    s << std::fixed;
    for (const Object& o : objects)
    {
        const char* what = o.wrapped ? "wrapped" : o.failed ? "FAILED " : o.baked ? "baked  " : o.cached ? "cached " : "skipped";
        s << "  " << what << " " << o.name << ": " << o.triangles << " triangles, radius " << std::setprecision(3) << o.radius
          << ", " << o.placements << (o.placements == 1 ? " placement" : " placements");
        if (o.wrapped || o.baked)
        {
            if (o.cached) s << ", from the cache";
            else s << ", baked in " << std::setprecision(1) << o.bakeSeconds << " s";
            if (!o.layout.empty()) s << ", " << o.layout;
        }
        if (!o.note.empty()) s << " (" << o.note << ")";
        s << "\n";
    }
    for (const std::string& m : leftAsMesh) s << "  left as mesh: " << m << "\n";
    s << objects.size() << " unique objects, " << placements << " placements: " << baked << " baked, " << cached << " from the cache, " << failed
      << " failed; " << leftAsMesh.size() << " subgraphs left as meshes; " << std::setprecision(1) << seconds << " s\n";
    return s.str();
}

ReliefLODBuilder::ReliefLODBuilder(const ReliefLODBuilderOptions& options) : _options(options) {}

std::uint64_t ReliefLODBuilder::contentKey(osg::Node* node) const
{
    // What the bake sees: the subgraph as OSG writes it (geometry, state, textures' pixels).
    std::ostringstream bytes;
    osgDB::ReaderWriter* rw = osgDB::Registry::instance()->getReaderWriterForExtension("osgb");
    if (rw && node)
    {
        osg::ref_ptr<osgDB::Options> o = new osgDB::Options("WriteImageHint=IncludeData");
        TextureSizes sizes; // (put back when it goes)
        node->accept(sizes);
        rw->writeNode(*node, bytes, o.get());
    }
    std::uint64_t h = fnv1a(bytes.str());
    return fnv1a(bakeOptionsKey(_options.bakeOptions()), h);
}

namespace {

// One build(): its stages and what they share. 1. find the objects (placements), 2. one bake
// per content key, 3. bake or read each, 4. wrap every placement in a ReliefLOD.
class BuildPass
{
public:
    BuildPass(const ReliefLODBuilder& b, const ReliefLODBuilderOptions& options, ReliefLODBuilderReport& r)
        : builder(b), o(options), report(r)
    {
    }

    // The options a build cannot go on with, by name; the cache folder made and probed.
    bool checkOptions(std::string& error)
    {
        namespace fs = std::filesystem;
        if (o.shardCount < 1 || o.shardIndex < 0 || o.shardIndex >= o.shardCount)
        {
            error = "ReliefLODBuilder: shard " + std::to_string(o.shardIndex + 1) + "/" + std::to_string(o.shardCount) + " is not one of 1.." +
                    std::to_string(std::max(1, o.shardCount));
            return false;
        }
        if (o.shardCount > 1 && o.cacheDir.empty())
        {
            error = "ReliefLODBuilder: a shard bakes into the cache, and no cache folder is given";
            return false;
        }
        if (!o.cacheDir.empty())
        {
            std::error_code ec;
            fs::create_directories(o.cacheDir, ec);
            std::string why;
            if (ec || !fs::is_directory(o.cacheDir) || !checkReliefAssetTarget((fs::path(o.cacheDir) / "probe.relief").string(), why))
            {
                error = "ReliefLODBuilder: cache folder " + o.cacheDir + ": " + (ec ? ec.message() : why.empty() ? "not a folder" : why);
                return false;
            }
        }
        if (!o.namePattern.empty())
        {
            try
            {
                pattern = std::regex(o.namePattern, std::regex::ECMAScript);
            }
            catch (const std::regex_error& e)
            {
                error = "ReliefLODBuilder: name pattern '" + o.namePattern + "': " + e.what();
                return false;
            }
        }
        return true;
    }

    // 1. The first qualifying node on each path from the root.
    void findObjects(osg::Node* scene)
    {
        findCycles(scene);
        anyTransform = placesWithTransforms(scene);
        visit(scene, nullptr, 0);
    }

    // 2. One bake per content key: shared nodes, and equal geometry in different nodes. Shards
    // split the keys in sorted order, so every machine agrees on who bakes what.
    void groupByContent()
    {
        for (const Placement& p : placements)
        {
            auto k = keyOf.find(p.node.get());
            if (k == keyOf.end()) k = keyOf.emplace(p.node.get(), builder.contentKey(p.node.get())).first;
            auto u = uniques.find(k->second);
            if (u == uniques.end())
            {
                ReliefLODBuilderReport::Object obj;
                obj.name = nodeLabel(p.node.get(), p.parent.get());
                obj.key = k->second;
                obj.triangles = trianglesOf(p.node.get());
                obj.radius = p.node->getBound().radius();
                report.objects.push_back(obj);
                u = uniques.emplace(k->second, Unique{p.node, report.objects.size() - 1, nullptr}).first;
                order.push_back(k->second);
            }
            ++report.objects[u->second.reportIndex].placements;
        }
        std::vector<std::uint64_t> sorted = order;
        std::sort(sorted.begin(), sorted.end());
        for (std::size_t k = 0; k < sorted.size(); ++k)
            if (int(k % std::size_t(o.shardCount)) == o.shardIndex) mine.insert(sorted[k]);
    }

    // 3. Bake (or read) each unique object, on as many threads as asked, each with its own context.
    bool bakeAll(std::string& error)
    {
        namespace fs = std::filesystem;
        std::atomic<std::size_t> next{0};
        std::atomic<int> done{0}, cachedCount{0};
        std::mutex mutex;
        std::string contextError;
        auto worker = [&] {
            osg::ref_ptr<HeadlessContext> context;
            for (std::size_t i = next++; i < order.size(); i = next++)
            {
                Unique& u = uniques[order[i]];
                ReliefLODBuilderReport::Object result;
                {
                    std::lock_guard<std::mutex> lock(mutex);
                    result = report.objects[u.reportIndex];
                }
                const bool ours = mine.count(order[i]) > 0;
                if (o.shardCount > 1 && !ours)
                {
                    // Another shard's: not read, not baked.
                    result.note = "another shard's";
                    const int d = ++done;
                    std::lock_guard<std::mutex> lock(mutex);
                    report.objects[u.reportIndex] = result;
                    if (o.progress) o.progress(d, int(order.size()), cachedCount.load());
                    continue;
                }
                const std::string path = o.cacheDir.empty() ? std::string() : (fs::path(o.cacheDir) / (hex(order[i]) + ".relief")).string();
                ReliefAsset asset;
                std::string err;
                bool have = !path.empty() && fs::exists(path) && readReliefAsset(path, asset, err);
                if (!have && !path.empty() && fs::exists(path))
                    OSG_WARN << "osgRelief::ReliefLODBuilder: cached bake " << path << " is unusable (" << err << "); baking again" << std::endl;
                result.cached = have;
                if (!have && ours)
                {
                    if (!context)
                    {
                        std::string why;
                        context = HeadlessContext::create(why);
                        if (!context)
                        {
                            std::lock_guard<std::mutex> lock(mutex);
                            if (contextError.empty()) contextError = why;
                            return;
                        }
                    }
                    BakeOptions bo = o.bakeOptions();
                    bo.threads = 1;
                    bo.progress = nullptr;
                    BakeReport br;
                    const auto t0 = std::chrono::steady_clock::now();
                    osg::ref_ptr<osg::Node> mesh = u.node;
                    if (ReliefBaker(context.get()).bake(mesh.get(), bo, asset, br, err))
                    {
                        have = true;
                        result.baked = true;
                        result.layout = br.layout;
                        if (br.poor) result.note = br.verdict;
                        if (!path.empty() && !writeReliefAsset(asset, path, err))
                            OSG_WARN << "osgRelief::ReliefLODBuilder: " << result.name << ": bake not cached: " << err << std::endl;
                    }
                    else
                    {
                        result.failed = true;
                        result.note = "bake failed: " + err;
                    }
                    result.bakeSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                }
                else if (!have)
                    result.note = "another shard's";
                if (have && o.shardCount == 1)
                {
                    osg::ref_ptr<ReliefImposter> imposter = new ReliefImposter;
                    if (imposter->setAsset(asset, err))
                    {
                        imposter->setName(result.name + " imposter");
                        u.imposter = imposter;
                        result.wrapped = true;
                        if (result.layout.empty())
                            result.layout = asset.combine == ReliefAsset::Combine::Intersection ? "hull"
                                : asset.combine == ReliefAsset::Combine::Partition              ? "faces"
                                                                                                : "";
                    }
                    else
                    {
                        result.failed = true;
                        result.note = "imposter refused the asset: " + err;
                    }
                }
                cachedCount += result.cached;
                const int d = ++done;
                std::lock_guard<std::mutex> lock(mutex);
                report.objects[u.reportIndex] = result;
                if (o.progress) o.progress(d, int(order.size()), cachedCount.load());
            }
        };
        const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
        const int jobs = std::max(1, std::min(int(order.size()), o.jobs > 0 ? o.jobs : hw));
        std::vector<std::thread> threads;
        for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
        worker();
        for (std::thread& t : threads) t.join();
        if (!contextError.empty() && done.load() < int(order.size()))
        {
            error = "ReliefLODBuilder: " + contextError;
            return false;
        }
        return true;
    }

    // 4. Wrap every placement of a baked object in a ReliefLOD of its own; the new root.
    osg::ref_ptr<osg::Node> wrap(osg::Node* scene)
    {
        osg::ref_ptr<osg::Node> root = scene;
        for (const Placement& p : placements)
        {
            const Unique& u = uniques[keyOf[p.node.get()]];
            ++report.placements;
            if (!u.imposter) continue;
            osg::ref_ptr<ReliefLOD> lod = new ReliefLOD;
            lod->setName(p.node->getName());
            lod->setThreshold(o.threshold);
            lod->addChild(p.node.get());
            lod->addChild(u.imposter.get());
            if (!p.parent)
            {
                root = lod;
                continue;
            }
            if (p.grouped)
            {
                p.parent->removeChildren(0, p.parent->getNumChildren());
                p.parent->addChild(lod.get());
                continue;
            }
            // The first slot of this parent that still holds the node (a node may sit twice under
            // one parent: each is a placement of its own).
            for (unsigned k = 0; k < p.parent->getNumChildren(); ++k)
                if (p.parent->getChild(k) == p.node.get())
                {
                    p.parent->setChild(k, lod.get());
                    break;
                }
        }
        for (const ReliefLODBuilderReport::Object& obj : report.objects)
        {
            report.cached += obj.cached;
            report.baked += obj.baked;
            report.failed += obj.failed;
        }
        return root;
    }

private:
    enum class Verdict { Object, Descend, Leave };
    struct Unique
    {
        osg::ref_ptr<osg::Node> node;
        std::size_t reportIndex = 0;
        osg::ref_ptr<ReliefImposter> imposter;
    };

    unsigned trianglesOf(osg::Node* n)
    {
        auto found = triangles.find(n);
        if (found != triangles.end()) return found->second;
        TriangleCounter c;
        n->accept(c);
        return triangles[n] = c.count;
    }

    void leave(osg::Node* n, osg::Node* parent, const std::string& why)
    {
        if (said.insert({n, why}).second) report.leftAsMesh.push_back(nodeLabel(n, parent) + ": " + why);
    }

    // Nodes whose subgraph holds a cycle: never measured (a bound or a visitor would not end),
    // only searched, and the cycle itself is reported where the walk meets it again.
    void findCycles(osg::Node* scene)
    {
        std::map<osg::Node*, int> state; // 1: on the path, 2: done
        std::function<bool(osg::Node*, int)> scan = [&](osg::Node* n, int depth) -> bool {
            const auto it = state.find(n);
            if (it != state.end()) return it->second == 1 || cyclic.count(n) > 0;
            if (depth > 4096) return false;
            state[n] = 1;
            bool c = false;
            if (osg::Group* g = n->asGroup())
                for (unsigned k = 0; k < g->getNumChildren(); ++k)
                    if (g->getChild(k)) c = scan(g->getChild(k), depth + 1) || c;
            state[n] = 2;
            if (c) cyclic.insert(n);
            return c;
        };
        scan(scene, 0);
    }

    // Does the scene place anything with transforms? Without any, the whole scene is one object.
    static bool placesWithTransforms(osg::Node* scene)
    {
        struct Find : osg::NodeVisitor
        {
            Find() : osg::NodeVisitor(TRAVERSE_ALL_CHILDREN) {}
            bool found = false;
            int depth = 0;
            void apply(osg::Transform&) override { found = true; }
            void apply(osg::Group& g) override
            {
                if (found || ++depth > 256) return; // (a cycle stops here; the walk below says so)
                traverse(g);
                --depth;
            }
        } find;
        scene->accept(find);
        return find.found;
    }

    // Whether `node` (hanging from `parent`, or the children of a transform grouped) is an object
    // by the options; says why not where it is not worth searching further.
    Verdict judge(osg::Node* node, osg::Node* label, osg::Node* parent)
    {
        const osg::BoundingSphere b = node->getBound();
        if (!b.valid()) return Verdict::Leave; // empty: nothing to bake
        if (!finiteSphere(b))
        {
            leave(label, parent, "its bounds are not finite (NaN or infinite vertices or matrices)");
            return Verdict::Leave;
        }
        const bool named = o.namePattern.empty() || std::regex_search(label->getName(), pattern) ||
                           (parent && std::regex_search(parent->getName(), pattern));
        if (!named || b.radius() > o.maxRadius) return Verdict::Descend;
        if (b.radius() < o.minRadius)
        {
            leave(label, parent, "radius " + std::to_string(b.radius()) + " below the minimum " + std::to_string(o.minRadius));
            return Verdict::Leave;
        }
        const unsigned t = trianglesOf(node);
        if (t < o.minTriangles)
        {
            if (t > 0) leave(label, parent, std::to_string(t) + " triangles, fewer than " + std::to_string(o.minTriangles));
            return Verdict::Leave;
        }
        return Verdict::Object;
    }

    // A transform that places a collection rather than one thing: a room of furniture, a block of
    // buildings. Its parts (its children, through plain groups) are spread out, the whole at least
    // twice as wide as the widest part, and two or more of them would be objects on their own:
    // each becomes its own ReliefLOD. A car's body and wheels, a building and its roof tanks,
    // overlap and stay one object.
    bool isCollection(osg::Transform* t)
    {
        std::vector<osg::Node*> parts;
        std::function<void(osg::Group*, int)> collect = [&](osg::Group* g, int depth) {
            for (unsigned k = 0; k < g->getNumChildren(); ++k)
            {
                osg::Node* c = g->getChild(k);
                if (!c || cyclic.count(c)) continue;
                osg::Group* cg = c->asGroup();
                if (cg && !c->asTransform() && depth < 8 && !dynamic_cast<osg::LOD*>(c)) collect(cg, depth + 1);
                else parts.push_back(c);
            }
        };
        collect(t, 0);
        if (parts.size() < 2) return false;
        double widest = 0.0;
        int worthOne = 0;
        osg::BoundingSphere whole;
        for (osg::Node* p : parts)
        {
            const osg::BoundingSphere b = p->getBound();
            if (!b.valid() || !finiteSphere(b)) continue;
            widest = std::max(widest, double(b.radius()));
            whole.expandBy(b);
            if (trianglesOf(p) >= std::max(1u, o.minTriangles)) ++worthOne;
        }
        return worthOne >= 2 && whole.valid() && whole.radius() > 2.0 * widest;
    }

    void visit(osg::Node* n, osg::Group* parent, int depth)
    {
        if (!n) return;
        if (onPath.count(n))
        {
            leave(n, parent, "part of a cycle in the graph; not followed");
            return;
        }
        if (depth > o.maxDepth)
        {
            leave(n, parent, "deeper than the maximum depth " + std::to_string(o.maxDepth));
            return;
        }
        if (dynamic_cast<ReliefLOD*>(n) || dynamic_cast<ReliefImposter*>(n)) return; // done already
        if (dynamic_cast<osg::PagedLOD*>(n) || dynamic_cast<osg::ProxyNode*>(n))
        {
            leave(n, parent, "paged or proxied (its children are not loaded here)");
            return;
        }
        osg::Group* g = n->asGroup();
        auto descend = [&] {
            if (!g) return;
            onPath.insert(n);
            for (unsigned k = 0; k < g->getNumChildren(); ++k) visit(g->getChild(k), g, depth + 1);
            onPath.erase(n);
        };
        if (cyclic.count(n))
        {
            descend();
            return;
        }
        if (osg::Transform* t = n->asTransform())
        {
            // A placement: what the transform holds is the object, in its own coordinates, so
            // that the same subgraph under many transforms is baked once.
            if (t->getNumChildren() == 0) return;
            osg::Matrixd m;
            t->computeLocalToWorldMatrix(m, nullptr);
            bool finite = true;
            for (int k = 0; k < 16; ++k) finite = finite && std::isfinite(m.ptr()[k]);
            if (!finite)
            {
                leave(n, parent, "its transform is not finite (NaN or infinite matrix)");
                return;
            }
            osg::ref_ptr<osg::Node> held = t->getChild(0);
            if (t->getNumChildren() > 1)
            {
                osg::ref_ptr<osg::Group> all = new osg::Group;
                all->setName(t->getName());
                for (unsigned k = 0; k < t->getNumChildren(); ++k) all->addChild(t->getChild(k));
                held = all;
            }
            bool cycle = false;
            for (unsigned k = 0; k < t->getNumChildren(); ++k) cycle = cycle || onPath.count(t->getChild(k)) || t->getChild(k) == n;
            Verdict v = cycle ? Verdict::Descend : judge(held.get(), t->getNumChildren() == 1 ? held.get() : n, t);
            if (v == Verdict::Object && isCollection(t)) v = Verdict::Descend;
            if (v == Verdict::Object) placements.push_back({t, held, t->getNumChildren() > 1});
            else if (v == Verdict::Descend) descend();
            return;
        }
        if (n->asGeode() || n->asGeometry() || (!parent && !anyTransform))
        {
            const Verdict v = judge(n, n, parent);
            if (v == Verdict::Object) placements.push_back({parent, n, false});
            else if (v == Verdict::Descend) descend();
            return;
        }
        descend();
    }

    const ReliefLODBuilder& builder;
    const ReliefLODBuilderOptions& o;
    ReliefLODBuilderReport& report;
    std::regex pattern; ///< o.namePattern, compiled by checkOptions
    std::map<osg::Node*, unsigned> triangles;
    std::vector<Placement> placements;
    std::set<osg::Node*> onPath, cyclic;
    std::set<std::pair<osg::Node*, std::string>> said;
    bool anyTransform = false;
    std::map<osg::Node*, std::uint64_t> keyOf;
    std::map<std::uint64_t, Unique> uniques;
    std::vector<std::uint64_t> order; ///< the content keys in the order first met
    std::set<std::uint64_t> mine;     ///< the keys this shard bakes
};

}

osg::ref_ptr<osg::Node> ReliefLODBuilder::build(osg::Node* scene, ReliefLODBuilderReport& report, std::string& error)
{
    const auto start = std::chrono::steady_clock::now();
    report = ReliefLODBuilderReport();
    if (!scene)
    {
        error = "ReliefLODBuilder: no scene";
        return nullptr;
    }
    BuildPass pass(*this, _options, report);
    if (!pass.checkOptions(error)) return nullptr;
    pass.findObjects(scene);
    pass.groupByContent();
    if (!pass.bakeAll(error)) return nullptr;
    osg::ref_ptr<osg::Node> root = pass.wrap(scene);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return root;
}

}
