/* osgRelief: relief-texture imposters for OpenSceneGraph. */
#ifndef OSGRELIEF_EXAMPLES_COMMANDLINE_H
#define OSGRELIEF_EXAMPLES_COMMANDLINE_H 1

// The example programs' command lines: osg::ArgumentParser reads them, osg::ApplicationUsage
// lists them (the format of osgviewer's --help, and of the help handler's screen in a viewer).
// Each option is declared once, with its help text and what it does; the checks of a value say
// what was expected and what was given.

#include <osg/ApplicationUsage>
#include <osg/ArgumentParser>

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace osgReliefExamples {

class CommandLine
{
public:
    CommandLine(const std::string& program, const std::string& usageLine, const std::string& description)
        : _program(program), _usage(new osg::ApplicationUsage(program))
    {
        _usage->setCommandLineUsage(usageLine);
        _usage->setDescription(description);
        flag("-h", "", [this] { _help = true; });
        flag("--help", "this list", [this] { _help = true; });
    }

    /** An option with a value (`arg` names it in the help, e.g. "<N>"); `handle` gets the last
      * value given and throws std::runtime_error (integer() and number() do) for a bad one. */
    void value(const std::string& name, const std::string& arg, const std::string& help, std::function<void(const std::string&)> handle)
    {
        _specs.push_back({name, true, std::move(handle), {}});
        _usage->addCommandLineOption(name + " " + arg, help);
    }
    /** An option without a value. */
    void flag(const std::string& name, const std::string& help, std::function<void()> handle)
    {
        _specs.push_back({name, false, {}, std::move(handle)});
        if (!help.empty()) _usage->addCommandLineOption(name, help);
    }

    /** Reads argv: options in the order they were declared (the last of a repeated one counts),
      * then what is left as positional arguments. False with `error` for a bad value, a missing
      * one or an unknown option. */
    bool parse(int& argc, char** argv, std::vector<std::string>& positional, std::string& error)
    {
        osg::ArgumentParser args(&argc, argv);
        args.setApplicationUsage(_usage.get());
        try
        {
            for (const Spec& s : _specs)
            {
                if (!s.takesValue)
                {
                    bool given = false;
                    while (args.read(s.name)) given = true;
                    if (given) s.onFlag();
                    continue;
                }
                std::string v;
                bool given = false;
                for (int pos; (pos = args.find(s.name)) > 0;)
                {
                    if (pos + 1 >= args.argc()) throw std::runtime_error(s.name + " needs a value");
                    v = args[pos + 1];
                    // Another option where the value should be (`--markdown --quick`): the value
                    // is missing, not a file named after the option.
                    if (std::any_of(_specs.begin(), _specs.end(), [&](const Spec& o) { return o.name == v; }))
                        throw std::runtime_error(s.name + " needs a value, got the option " + v);
                    args.remove(pos, 2);
                    given = true;
                }
                if (given) s.onValue(v);
            }
        }
        catch (const std::exception& e)
        {
            error = e.what();
            return false;
        }
        for (int i = 1; i < args.argc(); ++i)
        {
            if (args.isOption(i) && !args.isNumber(i))
            {
                error = std::string("unknown option '") + args[i] + "' (--help lists them)";
                return false;
            }
            positional.push_back(args[i]);
        }
        return true;
    }

    bool helpAsked() const { return _help; }
    void writeHelp(std::ostream& out) const
    {
        out << _usage->getDescription() << "\n\n";
        _usage->write(out, osg::ApplicationUsage::COMMAND_LINE_OPTION);
    }
    osg::ApplicationUsage* usage() const { return _usage.get(); }

    /** An integer in [lo, hi], or std::runtime_error naming the option. */
    static int integer(const std::string& name, const std::string& v, int lo, int hi)
    {
        char* end = nullptr;
        const long x = std::strtol(v.c_str(), &end, 10);
        if (v.empty() || *end || x < lo || x > hi)
            throw std::runtime_error(name + " expects an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v +
                                     "'");
        return int(x);
    }
    /** A depth hull's view count: 6, 10 or 18 (osgRelief::BakeOptions::hullViews), or
      * std::runtime_error naming the option. */
    static int hullViews(const std::string& name, const std::string& v)
    {
        const int n = integer(name, v, 6, 18);
        if (n != 6 && n != 10 && n != 18) throw std::runtime_error(name + " expects 6, 10 or 18, got '" + v + "'");
        return n;
    }
    /** A number in [lo, hi], or std::runtime_error naming the option. */
    static double number(const std::string& name, const std::string& v, double lo, double hi)
    {
        char* end = nullptr;
        const double x = std::strtod(v.c_str(), &end);
        if (v.empty() || *end || !(x >= lo && x <= hi))
            throw std::runtime_error(name + " expects a number in [" + shortNumber(lo) + ", " + shortNumber(hi) + "], got '" + v + "'");
        return x;
    }

private:
    static std::string shortNumber(double x)
    {
        std::string s = std::to_string(x);
        while (s.find('.') != std::string::npos && (s.back() == '0' || s.back() == '.'))
        {
            const bool dot = s.back() == '.';
            s.pop_back();
            if (dot) break;
        }
        return s;
    }

    struct Spec
    {
        std::string name;
        bool takesValue;
        std::function<void(const std::string&)> onValue;
        std::function<void()> onFlag;
    };
    std::string _program;
    osg::ref_ptr<osg::ApplicationUsage> _usage;
    std::vector<Spec> _specs;
    bool _help = false;
};

}

#endif
