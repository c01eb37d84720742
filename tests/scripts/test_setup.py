"""scripts/setup.sh's build without --torch: the configuration it asks for
(MIC_WITH_TORCH=OFF, no tests, no benchmarks) configures, defines no
target that links libtorch, and writes not-built.json naming exactly the
plugins whose mic_plugin() call says TORCH, which `mic plugins` and the
registry read; a bad option is refused."""
import glob
import json
import os
import re
import subprocess

from mic_testing import SOURCE


def torch_plugins():
    found = set()
    for f in glob.glob(os.path.join(SOURCE, "plugins", "*", "*", "CMakeLists.txt")):
        if re.search(r"mic_plugin\([^)]*TORCH", open(f).read()):
            name_dir = os.path.dirname(f)
            found.add((os.path.basename(os.path.dirname(name_dir)), os.path.basename(name_dir)))
    return found


def test_the_build_without_libtorch_configures_and_names_what_it_leaves_out(tmp_path):
    build = tmp_path / "build"
    p = subprocess.run(["cmake", "-S", SOURCE, "-B", str(build), "-DCMAKE_BUILD_TYPE=Release", "-DMIC_BUILD_TESTS=OFF",
                        "-DMIC_BUILD_BENCH=OFF", "-DMIC_WITH_TORCH=OFF"], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout + p.stderr
    expected = torch_plugins()
    assert {("lm", "gpt2"), ("policy", "duet"), ("policy", "learned")} <= expected
    listed = json.load(open(build / "plugins" / "not-built.json"))
    assert {(e["kind"], e["name"]) for e in listed["plugins"]} == expected
    assert "scripts/setup.sh --torch" in listed["how"]
    targets = subprocess.run(["cmake", "--build", str(build), "--target", "help"], capture_output=True, text=True).stdout
    assert "mic_planner_hli" in targets and "mic_perceiver_roasp_clip_labels" in targets
    for t in ["mic_lm_gpt2", "mic_policy_duet", "mic_policy_learned", "mic-learned-export", "mic-duet-forward",
              "mic_learned_inputs", "mic_torch_device", "mic_demo_selector_sentence_embedding"]:
        assert t not in targets, t
    # Turned on again, the file goes (a build folder with every plugin).
    p = subprocess.run(["cmake", "-S", SOURCE, "-B", str(build), "-DMIC_WITH_TORCH=ON"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert not (build / "plugins" / "not-built.json").exists()


def test_a_bad_option_is_refused():
    p = subprocess.run(["bash", os.path.join(SOURCE, "scripts", "setup.sh"), "--torhc"], capture_output=True, text=True)
    assert p.returncode == 2
    assert "unknown option '--torhc'" in p.stderr
