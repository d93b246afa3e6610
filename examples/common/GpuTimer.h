// GL_TIME_ELAPSED around a camera's drawing, for the programs' benchmarks (osgreliefbench --gpu,
// osgreliefcity --bench): begun in the camera's initial draw callback, read in its final one.
// lastMs stays -1 where the context has no timer queries (GL_ARB_timer_query).
#ifndef OSGRELIEF_EXAMPLES_GPUTIMER_H
#define OSGRELIEF_EXAMPLES_GPUTIMER_H

#include <osg/Camera>
#include <osg/GLExtensions>
#include <osg/RenderInfo>
#include <osg/State>

namespace osgReliefExamples {

struct GpuTimer
{
    GLuint query = 0;
    double lastMs = -1.0;
    struct Begin : osg::Camera::DrawCallback
    {
        GpuTimer* t;
        explicit Begin(GpuTimer* timer) : t(timer) {}
        void operator()(osg::RenderInfo& info) const override
        {
            osg::GLExtensions* ext = info.getState()->get<osg::GLExtensions>();
            if (!ext->isTimerQuerySupported) return;
            if (!t->query) ext->glGenQueries(1, &t->query);
            ext->glBeginQuery(GL_TIME_ELAPSED, t->query);
        }
    };
    struct End : osg::Camera::DrawCallback
    {
        GpuTimer* t;
        explicit End(GpuTimer* timer) : t(timer) {}
        void operator()(osg::RenderInfo& info) const override
        {
            osg::GLExtensions* ext = info.getState()->get<osg::GLExtensions>();
            if (!ext->isTimerQuerySupported || !t->query) return;
            ext->glEndQuery(GL_TIME_ELAPSED);
            GLuint64 ns = 0;
            ext->glGetQueryObjectui64v(t->query, GL_QUERY_RESULT, &ns);
            t->lastMs = ns * 1e-6;
        }
    };
    /** Times every frame `camera` draws. */
    void attach(osg::Camera* camera)
    {
        camera->setInitialDrawCallback(new Begin(this));
        camera->setFinalDrawCallback(new End(this));
    }
};

}

#endif
