// Test objects of different character for the report (doc/design.md, Measurement) and the tests:
// a car (a closed body with wheel arches and cavities under it), a statue (a figure on a
// pedestal: limbs, overhangs, concavities), and, from the city, a building.
#ifndef OSGRELIEF_SCENES_OBJECTS_H
#define OSGRELIEF_SCENES_OBJECTS_H

#include <osgRelief/Heightfield>

#include <osg/Geode>
#include <osg/Program>

#include <string>
#include <vector>

namespace osgReliefScenes {

/** About 4.4 x 1.9 x 1.5: body, cabin with dark windows, four wheels with hubs, bumpers, lights. */
osg::ref_ptr<osg::Geode> carMesh();

/** About 1.2 x 1.2 x 2.6: a figure with a raised arm on a stepped pedestal, smooth limbs. */
osg::ref_ptr<osg::Geode> statueMesh();

/** City archetype 3 (a classic block: cornice, ledges, recessed windows, roof units). */
osg::ref_ptr<osg::Geode> buildingMesh();

/** A heightfield over the unit square as 2 (N-1)^2 triangles, grey (0.8, as the imposter's
  * albedo without colour), smooth normals. */
osg::ref_ptr<osg::Geode> heightfieldMesh(const osgRelief::Heightfield& field);

/** "car", "statue", "building". */
const std::vector<std::string>& objectNames();
osg::ref_ptr<osg::Geode> object(const std::string& name);

}

#endif
