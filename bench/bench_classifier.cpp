// bench_classifier: agreement of the gradient classifier with the simulator's ground-truth
// labels, confusion matrices for the default (central) and the paper mode, sigma 0/30/50 mm,
// both scenes. Usage: bench_classifier [--scans N]
#include <tool_support/command_line.h>
#include <pcl_semantic/classification/gradient_classifier.h>
#include <pcl_semantic/simulation/scan_simulator.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <iostream>

using namespace pcl_semantic;
using Classifier = GradientClassifier<pcl::PointXYZ, PointXYZSemantic>;

namespace
{
const char* kUsage = "usage: bench_classifier [--scans N]\n";

int
run(const CommandLine& cl)
{
  cl.requirePositional(0, 0);
  const int scans = cl.getInteger("--scans", 4, 1, 64);
  std::printf("| scene | sigma (mm) | mode | agreement | floor→floor | object→object | ceiling→ceiling | ms/scan |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const std::string scene_name : {"corridor", "arena"}) {
    for (double sigma : {0.0, 0.03, 0.05}) {
      ScannerModel scanner;
      scanner.setRangeNoiseSigma(sigma);
      ScanSimulator sim(Scene::byName(scene_name), scanner);
      const auto sequence = sim.simulateSequence(scans, 7);
      for (auto mode : {Classifier::Mode::Central, Classifier::Mode::Paper}) {
        // confusion[truth][predicted] over valid points whose truth is not artefact
        std::array<std::array<std::size_t, kNumLabels>, kNumLabels> confusion{};
        double ms = 0;
        for (const auto& s : sequence) {
          Classifier c;
          c.setMode(mode);
          c.setSigma(0.03); // the classifier keeps the nominal sensor sigma whatever the noise
          c.setInputCloud(s.cloud);
          if (cl.has("--smoothing"))
            c.setRangeSmoothing(cl.getInteger("--smoothing", 2, 0, 20));
          if (cl.has("--central-dmin") && mode == Classifier::Mode::Central)
            c.setMinDistance(cl.getNumber("--central-dmin", 0.06, 0.001, 1.0));
          pcl::PointCloud<PointXYZSemantic> out;
          const auto t0 = std::chrono::steady_clock::now();
          c.filter(out);
          ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          for (std::size_t i = 0; i < out.size(); ++i) {
            const std::uint32_t truth = (*s.labels)[i].label;
            if (truth == 0 || truth == 4 || !std::isfinite(out[i].x))
              continue;
            ++confusion[truth][out[i].label < kNumLabels ? out[i].label : 0];
          }
        }
        std::size_t total = 0, good = 0;
        std::array<double, kNumLabels> recall{};
        for (std::uint32_t t = 1; t <= 3; ++t) {
          std::size_t row = 0;
          for (std::uint32_t p = 0; p < kNumLabels; ++p)
            row += confusion[t][p];
          total += row;
          good += confusion[t][t];
          recall[t] = row ? 100.0 * confusion[t][t] / row : 0.0;
        }
        std::printf("| %s | %.0f | %s | %.2f %% | %.2f %% | %.2f %% | %.2f %% | %.2f |\n", scene_name.c_str(),
                    sigma * 1000, mode == Classifier::Mode::Central ? "central (default)" : "paper",
                    100.0 * good / total, recall[1], recall[2], recall[3], ms / scans);
        if (sigma == 0.03) {
          std::printf("|   | confusion (rows truth, cols predicted: unknown floor object ceiling artefact) | | |\n");
          for (std::uint32_t t = 1; t <= 3; ++t)
            std::printf("|   | %s: %zu %zu %zu %zu %zu | | |\n", labelName(t), confusion[t][0], confusion[t][1],
                        confusion[t][2], confusion[t][3], confusion[t][4]);
        }
      }
    }
  }
  return 0;
}
} // namespace

int
main(int argc, char** argv)
{
  return runTool("bench_classifier", kUsage, run, argc, argv, {}, {"--scans", "--smoothing", "--central-dmin"});
}
