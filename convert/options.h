// keyfit fit's and verify's options by name, for programs that take them by name (the Python
// package, python/): the command's names (with '-' or '_'), choices and checks, set on the same
// requests the command fills. The choice words are the command's (cli/ uses these tables).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "convert/fit.h"
#include "convert/verify.h"

namespace keyfit {

template <typename T>
using Choices = std::vector<std::pair<std::string, T>>;

const Choices<KeyMode>& KeyModeChoices();              // per-channel, per-joint
const Choices<TangentMode>& TangentModeChoices();      // broken, smooth
const Choices<bool>& InterpolationChoices();           // cubic (false), linear (true)
const Choices<RotationError>& RotationErrorChoices();  // channel, joint
const Choices<bool>& OnOffChoices();                   // on, off
const Choices<bool>& CompressChoices();                // none (false), meshopt (true)
const Choices<bool>& UpChoices();                      // y (false), z (true)

// Sets option `name` of a request from `value`'s text: "rotation-tolerance" (or
// "rotation_tolerance") "0.25"; a flag ("bound", "quantize", "embed", "polish") from "true" or
// "false"; "tolerance" (PATTERN=VALUE) once per value, added to those before. Throws UsageError
// naming the option for an unknown name or a value the command would refuse (a tolerance not
// above 0, a choice not among its words, a unit keyfit does not know).
void SetFitOption(FitRequest* request, std::string name, const std::string& value);
void SetVerifyOption(VerifyRequest* request, std::string name, const std::string& value);

// Every option of a fit request by its command-line name with its value as set, as one JSON
// object's text (the settings a batch hashes to know whether a clip was fitted as it would be now).
std::string DescribeFitOptions(const FitRequest& request);

// The names SetFitOption and SetVerifyOption take ('-' spelling), in the command's order.
const std::vector<std::string>& FitOptionNames();
const std::vector<std::string>& VerifyOptionNames();

}  // namespace keyfit
