#pragma once
/// \file wetdem.hpp
/// Umbrella header: everything of wetdem.

#include "annulus_wall.hpp"
#include "box.hpp"
#include "config.hpp"
#include "contact.hpp"
#include "contact_events.hpp"
#include "contact_model.hpp"
#include "cylinder_wall.hpp"
#include "diagnostics.hpp"
#include "initial_liquid.hpp"
#include "linear_viscoelastic.hpp"
#include "liquid_migration.hpp"
#include "neighbor_list.hpp"
#include "pair_forces.hpp"
#include "particles.hpp"
#include "plane_wall.hpp"
#include "simulation.hpp"
#include "sliding_friction.hpp"
#include "velocity_verlet.hpp"
#include "walls.hpp"
#include "willett_capillary.hpp"
