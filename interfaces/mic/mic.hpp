// Everything a plugin needs: include this one header.
#pragma once
#include "mic/demo_selector.hpp"
#include "mic/errors.hpp"
#include "mic/language_model.hpp"
#include "mic/perceiver.hpp"
#include "mic/planner.hpp"
#include "mic/plugin.hpp"
#include "mic/policy.hpp"
