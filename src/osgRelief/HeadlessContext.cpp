#include <osgRelief/HeadlessContext>

#include <osg/GL>
#include <osg/GLObjects>
#include <osg/Notify>
#include <osgViewer/Viewer>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>
#include <cstring>
#include <sstream>
#include <vector>

namespace osgRelief {

namespace {

bool hasExtension(const char* list, const char* name)
{
    if (!list) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = list; (p = std::strstr(p, name)); p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

std::string eglErrorName(EGLint e)
{
    switch (e)
    {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    default: {
        std::ostringstream s;
        s << "EGL error 0x" << std::hex << e;
        return s.str();
    }
    }
}

// Displays to try, best first: hardware devices, then Mesa's surfaceless platform.
struct Candidate
{
    EGLDisplay display;
    std::string platform;
};

std::vector<Candidate> candidateDisplays(std::string& notes)
{
    std::vector<Candidate> out;
    const char* clientExts = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!clientExts)
    {
        notes += "EGL has no client extensions (EGL 1.5 or EGL_EXT_client_extensions needed); ";
        return out;
    }
    auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (!getPlatformDisplay)
    {
        notes += "eglGetPlatformDisplayEXT is missing; ";
        return out;
    }
    const char* forced = std::getenv("OSGRELIEF_EGL_PLATFORM");
    const std::string force = forced ? forced : "";
    if (force != "surfaceless" && hasExtension(clientExts, "EGL_EXT_platform_device"))
    {
        auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
        auto queryDeviceString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(eglGetProcAddress("eglQueryDeviceStringEXT"));
        EGLDeviceEXT devices[16];
        EGLint count = 0;
        if (queryDevices && queryDevices(16, devices, &count))
            for (EGLint d = 0; d < count; ++d)
            {
                const char* exts = queryDeviceString ? queryDeviceString(devices[d], EGL_EXTENSIONS) : nullptr;
                // Mesa lists its software rasterizer as a device too; surfaceless is the same thing.
                if (hasExtension(exts, "EGL_MESA_device_software")) continue;
                EGLDisplay dpy = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[d], nullptr);
                if (dpy != EGL_NO_DISPLAY) out.push_back({dpy, "device"});
            }
    }
    if (force != "device" && hasExtension(clientExts, "EGL_MESA_platform_surfaceless"))
    {
        EGLDisplay dpy = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (dpy != EGL_NO_DISPLAY) out.push_back({dpy, "surfaceless"});
    }
    if (out.empty())
    {
        if (force == "device") notes += "OSGRELIEF_EGL_PLATFORM=device but EGL lists no hardware device; ";
        else if (force == "surfaceless") notes += "OSGRELIEF_EGL_PLATFORM=surfaceless but EGL_MESA_platform_surfaceless is missing; ";
        else notes += "no EGL hardware device and no EGL_MESA_platform_surfaceless; ";
    }
    return out;
}

}

// HeadlessContext's EGL plumbing (a friend: it reads the display and config), for the windows.
struct HeadlessContextEGL
{
    // A new context like the given one's, current-able with makeCurrent(c, context); null if
    // EGL refuses another context.
    static void* createSiblingContext(const HeadlessContext& c);
    static bool makeCurrent(const HeadlessContext& c, void* context);
    static void destroyContext(const HeadlessContext& c, void* context);
    // A window object for OSG with a GL context of its own on the display (same version and
    // profile), so each viewer starts from default GL state. OSG files GL objects by context
    // id and recycles ids; a new window forgets deletions an earlier one left queued under
    // its id. Null if EGL refuses another context.
    static osg::ref_ptr<osgViewer::GraphicsWindow> createWindow(const HeadlessContext& c, int width, int height);
};

// The window OSG sees: every makeCurrent is the real eglMakeCurrent, with its real result.
class EGLWindow : public osgViewer::GraphicsWindowEmbedded
{
public:
    EGLWindow(osg::GraphicsContext::Traits* traits, const HeadlessContext* context, void* gl)
        : osgViewer::GraphicsWindowEmbedded(traits), _context(context), _gl(gl)
    {
        // A recycled context id may still hold deletions queued by an earlier window; those
        // names belonged to its own GL context, not to this one. Forget them.
        if (getState()) osg::discardAllGLObjects(getState()->getContextID());
    }
    ~EGLWindow() override
    {
        if (_gl) HeadlessContextEGL::destroyContext(*_context, _gl);
    }

    bool valid() const override { return _context.valid() && _gl; }
    bool realizeImplementation() override { return true; }
    bool isRealizedImplementation() const override { return true; }
    bool makeCurrentImplementation() override { return HeadlessContextEGL::makeCurrent(*_context, _gl); }
    bool releaseContextImplementation() override { return _context->release(); }
    void swapBuffersImplementation() override {}
    void closeImplementation() override {}

private:
    osg::ref_ptr<const HeadlessContext> _context;
    void* _gl;
};

osg::ref_ptr<HeadlessContext> HeadlessContext::create(const Options& options, std::string& error)
{
    std::string notes;
    for (const Candidate& c : candidateDisplays(notes))
    {
        EGLint major = 0, minor = 0;
        if (!eglInitialize(c.display, &major, &minor))
        {
            notes += c.platform + ": eglInitialize failed (" + eglErrorName(eglGetError()) + "); ";
            continue;
        }
        if (!eglBindAPI(EGL_OPENGL_API))
        {
            notes += c.platform + ": no desktop OpenGL API (" + eglErrorName(eglGetError()) + "); ";
            eglTerminate(c.display);
            continue;
        }
        const char* exts = eglQueryString(c.display, EGL_EXTENSIONS);
        EGLConfig config = nullptr;
        if (!hasExtension(exts, "EGL_KHR_no_config_context"))
        {
            const EGLint attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
            EGLint n = 0;
            if (!eglChooseConfig(c.display, attribs, &config, 1, &n) || n < 1)
            {
                notes += c.platform + ": no OpenGL config; ";
                eglTerminate(c.display);
                continue;
            }
        }
        if (!hasExtension(exts, "EGL_KHR_surfaceless_context"))
        {
            notes += c.platform + ": no EGL_KHR_surfaceless_context; ";
            eglTerminate(c.display);
            continue;
        }
        // Compatibility profile: OSG's fixed-function state and our shaders together.
        EGLContext ctx = EGL_NO_CONTEXT;
        EGLint lastError = EGL_SUCCESS;
        int chosen[2] = {0, 0};
        const int versions[][2] = {{4, 6}, {4, 5}, {4, 3}, {4, 1}, {3, 3}};
        for (const auto& v : versions)
        {
            if (v[0] < options.minMajor || (v[0] == options.minMajor && v[1] < options.minMinor)) continue;
            lastError = EGL_BAD_MATCH;
            const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                      v[0],
                                      EGL_CONTEXT_MINOR_VERSION,
                                      v[1],
                                      EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                      EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT,
                                      EGL_NONE};
            ctx = eglCreateContext(c.display, config, EGL_NO_CONTEXT, attribs);
            if (ctx != EGL_NO_CONTEXT)
            {
                chosen[0] = v[0];
                chosen[1] = v[1];
                break;
            }
            lastError = eglGetError();
        }
        if (ctx == EGL_NO_CONTEXT)
        {
            std::ostringstream s;
            s << c.platform << ": no OpenGL " << options.minMajor << "." << options.minMinor << "+ compatibility context ("
              << (lastError == EGL_SUCCESS ? std::string("newer than any this library asks for, 4.6") : eglErrorName(lastError)) << "); ";
            notes += s.str();
            eglTerminate(c.display);
            continue;
        }
        if (!eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx))
        {
            notes += c.platform + ": eglMakeCurrent failed (" + eglErrorName(eglGetError()) + "); ";
            eglDestroyContext(c.display, ctx);
            eglTerminate(c.display);
            continue;
        }
        osg::ref_ptr<HeadlessContext> hc = new HeadlessContext;
        hc->_display = c.display;
        hc->_context = ctx;
        hc->_platform = c.platform;
        hc->_config = config;
        hc->_requestedMajor = chosen[0];
        hc->_requestedMinor = chosen[1];
        auto str = [](GLenum e) {
            const GLubyte* s = glGetString(e);
            return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
        };
        hc->_vendor = str(GL_VENDOR);
        hc->_renderer = str(GL_RENDERER);
        hc->_version = str(GL_VERSION);
        std::sscanf(hc->_version.c_str(), "%d.%d", &hc->_major, &hc->_minor);
        if (hc->_major < options.minMajor || (hc->_major == options.minMajor && hc->_minor < options.minMinor))
        {
            std::ostringstream s;
            s << c.platform << ": OpenGL is '" << hc->_version << "', " << options.minMajor << "." << options.minMinor << " needed; ";
            notes += s.str();
            continue; // the destructor releases it
        }
        OSG_INFO << "osgRelief: headless OpenGL: " << hc->description() << std::endl;
        error.clear();
        return hc;
    }
    error = "osgRelief::HeadlessContext: no headless OpenGL context: " +
        (notes.empty() ? std::string("EGL found nothing") : notes.substr(0, notes.size() - 2));
    OSG_WARN << error << std::endl;
    return nullptr;
}

HeadlessContext::~HeadlessContext()
{
    if (_display)
    {
        if (eglGetCurrentContext() == static_cast<EGLContext>(_context))
            eglMakeCurrent(static_cast<EGLDisplay>(_display), EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (_context) eglDestroyContext(static_cast<EGLDisplay>(_display), static_cast<EGLContext>(_context));
        // The display is shared by every context on it within the process; leave it initialized.
    }
}

bool HeadlessContext::makeCurrent() const
{
    return eglMakeCurrent(static_cast<EGLDisplay>(_display), EGL_NO_SURFACE, EGL_NO_SURFACE, static_cast<EGLContext>(_context)) == EGL_TRUE;
}

bool HeadlessContext::release() const
{
    return eglMakeCurrent(static_cast<EGLDisplay>(_display), EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT) == EGL_TRUE;
}

void* HeadlessContextEGL::createSiblingContext(const HeadlessContext& c)
{
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                              c._requestedMajor,
                              EGL_CONTEXT_MINOR_VERSION,
                              c._requestedMinor,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT,
                              EGL_NONE};
    eglBindAPI(EGL_OPENGL_API);
    EGLContext ctx = eglCreateContext(static_cast<EGLDisplay>(c._display), static_cast<EGLConfig>(c._config), EGL_NO_CONTEXT, attribs);
    if (ctx == EGL_NO_CONTEXT)
    {
        OSG_WARN << "osgRelief::HeadlessContext: eglCreateContext for a window failed (" << eglErrorName(eglGetError()) << ")" << std::endl;
        return nullptr;
    }
    return ctx;
}

bool HeadlessContextEGL::makeCurrent(const HeadlessContext& c, void* context)
{
    return eglMakeCurrent(static_cast<EGLDisplay>(c._display), EGL_NO_SURFACE, EGL_NO_SURFACE, static_cast<EGLContext>(context)) == EGL_TRUE;
}

void HeadlessContextEGL::destroyContext(const HeadlessContext& c, void* context)
{
    if (eglGetCurrentContext() == static_cast<EGLContext>(context))
        eglMakeCurrent(static_cast<EGLDisplay>(c._display), EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(static_cast<EGLDisplay>(c._display), static_cast<EGLContext>(context));
}

std::string HeadlessContext::description() const { return _renderer + ", OpenGL " + _version + " (EGL " + _platform + ")"; }

osg::ref_ptr<osgViewer::GraphicsWindow> HeadlessContextEGL::createWindow(const HeadlessContext& c, int width, int height)
{
    osg::ref_ptr<osg::GraphicsContext::Traits> traits = new osg::GraphicsContext::Traits;
    traits->x = 0;
    traits->y = 0;
    traits->width = width;
    traits->height = height;
    traits->windowDecoration = false;
    traits->doubleBuffer = false;
    traits->pbuffer = true;
    void* gl = createSiblingContext(c);
    if (!gl) return nullptr;
    return new EGLWindow(traits.get(), &c, gl);
}

bool HeadlessContext::setUpCamera(osg::Camera& camera, int width, int height)
{
    osg::ref_ptr<osgViewer::GraphicsWindow> window = HeadlessContextEGL::createWindow(*this, width, height);
    if (!window) return false;
    camera.setGraphicsContext(window.get());
    camera.setViewport(0, 0, width, height);
    // No default framebuffer to draw to or read from: cameras render into FBOs. GL_NONE keeps
    // OSG from calling glDrawBuffer/glReadBuffer itself, which it does before binding the FBO,
    // where GL_COLOR_ATTACHMENT0 on the surfaceless default framebuffer is GL_INVALID_OPERATION;
    // a bound FBO draws to and reads from its colour attachment 0 by default.
    camera.setDrawBuffer(GL_NONE);
    camera.setReadBuffer(GL_NONE);
    return true;
}

void HeadlessContext::setUpViewer(osgViewer::Viewer& viewer, int width, int height)
{
    osg::Camera* camera = viewer.getCamera();
    if (!setUpCamera(*camera, width, height)) return;
    viewer.setThreadingModel(osgViewer::ViewerBase::SingleThreaded);
    camera->setProjectionMatrixAsPerspective(30.0, double(width) / height, 1.0, 1000.0);
    // Make current every frame: other viewers (a baker, say) use contexts of their own.
    viewer.setReleaseContextAtEndOfFrameHint(true);
}

}
