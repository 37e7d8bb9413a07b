// The quality presets' one table (firmware/daemon quality_preset.hpp): `default` is the daemon's own defaults knob
// for knob, so a default session is what it was before presets; `eco` does no more work than default on any knob and
// `best` no less; every preset's knobs are ones the paths accept.
#include "facelight/daemon/quality_preset.hpp"

#include <gtest/gtest.h>

#include "facelight/daemon/back_path.hpp"
#include "facelight/daemon/front_path.hpp"
#include "facelight/render/renderer.hpp"
#include "facelight/scene/scene_policy.hpp"

namespace facelight::daemon {
namespace {

using board::QualityPreset;

TEST(QualityPreset, DefaultIsTheDaemonsOwnDefaults) {
  const PresetKnobs k = presetKnobs(QualityPreset::Default);
  const FrontPathSettings front;
  EXPECT_EQ(k.detectEvery, front.tracker.detectEvery);
  EXPECT_EQ(k.detectEvery, front.scenePolicy.detectEvery);
  EXPECT_EQ(k.detectEveryStill, front.scenePolicy.detectEveryStill);
  EXPECT_EQ(k.detectEveryFast, front.scenePolicy.detectEveryFast);
  EXPECT_EQ(k.detectScale, front.preprocess.resize);
  const BackPathSettings back;
  EXPECT_EQ(k.tagDecimate, back.detector.decimate);
  EXPECT_EQ(k.bakeBand, back.bakeBand);
  EXPECT_EQ(k.bakeSamples, back.bakeSamples);
  EXPECT_EQ(k.relightAbove_deg, back.scenePolicy.relightAbove_deg);
  EXPECT_EQ(k.renderBand, back.renderer.maxBand);
  EXPECT_EQ(k.shadowMapSize, back.renderer.shadowMapSize);
  const gl::RendererOptions renderer;  // what BackPath::create used before the presets
  EXPECT_EQ(back.renderer.maxBand, renderer.maxBand);
  EXPECT_EQ(back.renderer.shadowMapSize, renderer.shadowMapSize);
  EXPECT_EQ(back.renderer.shading, renderer.shading);
  EXPECT_EQ(back.renderer.shadowCatcher, renderer.shadowCatcher);
  EXPECT_EQ(back.renderer.groundExtent_m, renderer.groundExtent_m);
  EXPECT_EQ(back.renderer.reuseShadowMap, renderer.reuseShadowMap);
  // The struct's own initialisers are the same table's default row.
  const PresetKnobs plain;
  EXPECT_EQ(plain.detectEvery, k.detectEvery);
  EXPECT_EQ(plain.shadowMapSize, k.shadowMapSize);
  EXPECT_EQ(plain.relightAbove_deg, k.relightAbove_deg);
}

TEST(QualityPreset, EcoDoesLessAndBestMoreOnEveryKnob) {
  const PresetKnobs eco = presetKnobs(QualityPreset::Eco);
  const PresetKnobs def = presetKnobs(QualityPreset::Default);
  const PresetKnobs best = presetKnobs(QualityPreset::Best);
  // Fewer detections, sparser fit, fewer bands, fewer rays, fewer texels, fewer re-projections; and the reverse.
  EXPECT_GT(eco.detectEvery, def.detectEvery);
  EXPECT_LT(best.detectEvery, def.detectEvery);
  EXPECT_GE(eco.detectEveryStill, def.detectEveryStill);
  EXPECT_LE(best.detectEveryStill, def.detectEveryStill);
  EXPECT_GE(eco.detectEveryFast, def.detectEveryFast);
  EXPECT_LE(best.detectEveryFast, def.detectEveryFast);
  EXPECT_LT(eco.detectScale, def.detectScale);
  EXPECT_GE(best.detectScale, def.detectScale);
  EXPECT_GE(eco.tagDecimate, def.tagDecimate);
  EXPECT_LT(best.tagDecimate, def.tagDecimate);
  EXPECT_LE(eco.renderBand, def.renderBand);
  EXPECT_GE(best.renderBand, def.renderBand);
  EXPECT_LE(eco.bakeBand, def.bakeBand);
  EXPECT_GE(best.bakeBand, def.bakeBand);
  EXPECT_LE(eco.bakeSamples, def.bakeSamples);
  EXPECT_GE(best.bakeSamples, def.bakeSamples);
  EXPECT_LT(eco.shadowMapSize, def.shadowMapSize);
  EXPECT_GE(best.shadowMapSize, def.shadowMapSize);
  EXPECT_GT(eco.relightAbove_deg, def.relightAbove_deg);
  EXPECT_LT(best.relightAbove_deg, def.relightAbove_deg);
}

TEST(QualityPreset, EveryPresetsKnobsAreOnesThePathsTake) {
  for (QualityPreset p : board::kQualityPresets) {
    const PresetKnobs k = presetKnobs(p);
    const char* name = board::qualityPresetName(p);
    EXPECT_GE(k.detectEveryFast, 1) << name;
    EXPECT_LE(k.detectEveryFast, k.detectEvery) << name;
    EXPECT_LE(k.detectEvery, k.detectEveryStill) << name;
    face::PreprocessOptions pre = FrontPathSettings{}.preprocess;
    pre.resize = k.detectScale;
    EXPECT_TRUE(pre.validate().ok()) << name;
    tracking::TagDetectorSettings tags;
    tags.decimate = k.tagDecimate;
    EXPECT_TRUE(tags.validate().ok()) << name;
    EXPECT_GE(k.renderBand, 0) << name;
    EXPECT_LE(k.renderBand, gl::kMaxRenderBand) << name;
    EXPECT_GE(k.bakeBand, 0) << name;
    EXPECT_LE(k.bakeBand, gl::kMaxRenderBand) << name;
    EXPECT_GE(k.bakeSamples, 1) << name;
    EXPECT_GE(k.shadowMapSize, 16) << name;  // gl::Renderer::create's range
    EXPECT_LE(k.shadowMapSize, 8192) << name;
    scene::ScenePolicySettings policy;
    policy.detectEvery = k.detectEvery;
    policy.detectEveryStill = k.detectEveryStill;
    policy.detectEveryFast = k.detectEveryFast;
    policy.relightAbove_deg = k.relightAbove_deg;
    EXPECT_EQ(scene::validate(policy), std::nullopt) << name;
  }
}

}  // namespace
}  // namespace facelight::daemon
