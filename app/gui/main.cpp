// decant: the operator and annotation application.
//
//   decant                              opens the main window
//   decant --sequence DIR [--frame N]  opens a recorded sequence
//   decant --pour --container ID --target-ml T --initial-ml I [--seed N]
//                                       pours in closed loop in the simulator, live
//   decant --screenshot FILE.png [--panel NAME] [--sequence DIR --frame N]
//                                       renders the window offscreen to FILE.png and exits
//   decant --dataset DIR                opens a folder of sequences in the dataset browser
//   decant --calibration-views DIR [--board 8x6]
//                                       opens checkerboard views in the calibration panel, solves
//   decant --screenshot FILE.png --pour ... --after-frames N
//                                       (--panel pour alone: the default pour, 150 frames in)
//                                       the live pour view once N frames have been shown
#include <QApplication>
#include <QCommandLineParser>
#include <QElapsedTimer>
#include <QLabel>
#include <QLineEdit>
#include <QPixmap>
#include <QSlider>
#include <QTimer>
#include <cmath>
#include <cstdio>

#include "app/backends/backends.h"
#include "decant/base/allocator.h"
#include "ui/application.h"
#include "ui/main_window.h"
#include "ui/panels/calibration_panel.h"
#include "ui/panels/dataset_panel.h"
#include "ui/panels/labels_panel.h"
#include "ui/panels/pour_panel.h"
#include "ui/panels/scene_panel.h"
#include "ui/panels/sequence_panel.h"

int main(int argc, char** argv) {
  decant::TuneAllocator();
  // A screenshot needs no display: render offscreen unless the caller chose a platform.
  // The 3D view needs OpenGL, which offscreen has not: its screenshot uses the display (under
  // xvfb-run on a machine without one).
  bool screenshot = false, scene = false;
  for (int i = 1; i < argc; ++i) {
    const QByteArray arg(argv[i]);
    if (arg == "--screenshot" || arg.startsWith("--screenshot=")) screenshot = true;
    if (arg == "--panel=scene" ||
        (arg == "--panel" && i + 1 < argc && QByteArray(argv[i + 1]) == "scene"))
      scene = true;
  }
  const bool display =
      !qEnvironmentVariableIsEmpty("DISPLAY") || !qEnvironmentVariableIsEmpty("WAYLAND_DISPLAY");
  if (screenshot && !(scene && display) && qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM"))
    qputenv("QT_QPA_PLATFORM", "offscreen");

  decant::ui::Application app(argc, argv);
  QApplication::setApplicationName(QStringLiteral("decant"));
  QApplication::setOrganizationName(QStringLiteral("Decant"));
  QApplication::setApplicationVersion(QStringLiteral(DECANT_VERSION));

  QCommandLineParser parser;
  parser.setApplicationDescription(QStringLiteral("Decant: pour a chosen amount of liquid"));
  parser.addHelpOption();
  parser.addVersionOption();
  const QCommandLineOption shot(QStringLiteral("screenshot"),
                                QStringLiteral("Render the window offscreen to <file> and exit."),
                                QStringLiteral("file"));
  const QCommandLineOption panel(QStringLiteral("panel"), QStringLiteral("Panel to show first."),
                                 QStringLiteral("name"));
  const QCommandLineOption sequence(QStringLiteral("sequence"),
                                    QStringLiteral("A recorded sequence to open."),
                                    QStringLiteral("dir"));
  const QCommandLineOption frame(QStringLiteral("frame"),
                                 QStringLiteral("Frame of --sequence to show."),
                                 QStringLiteral("index"), QStringLiteral("0"));
  const QCommandLineOption pour(QStringLiteral("pour"),
                                QStringLiteral("Start a simulated closed-loop pour at once."));
  const QCommandLineOption container(QStringLiteral("container"),
                                     QStringLiteral("Target container of --pour."),
                                     QStringLiteral("id"), QStringLiteral("tan_mug"));
  const QCommandLineOption target(QStringLiteral("target-ml"),
                                  QStringLiteral("Amount --pour pours."), QStringLiteral("ml"),
                                  QStringLiteral("150"));
  const QCommandLineOption initial(QStringLiteral("initial-ml"),
                                   QStringLiteral("In the source for --pour."),
                                   QStringLiteral("ml"), QStringLiteral("350"));
  const QCommandLineOption after(QStringLiteral("after-frames"),
                                 QStringLiteral("With --screenshot and --pour: shoot after this "
                                                "many frames of the pour."),
                                 QStringLiteral("n"), QStringLiteral("150"));
  const QCommandLineOption blend(QStringLiteral("thermal-blend"),
                                 QStringLiteral("With --pour: blend the registered thermal image "
                                                "over RGB, 0-100."),
                                 QStringLiteral("percent"), QStringLiteral("0"));
  const QCommandLineOption views(QStringLiteral("calibration-views"),
                                 QStringLiteral("Checkerboard views (rgb/ and thermal/, or one "
                                                "camera's images) to open in the calibration "
                                                "panel and solve."),
                                 QStringLiteral("dir"));
  const QCommandLineOption board(QStringLiteral("board"),
                                 QStringLiteral("With --calibration-views: inner corners."),
                                 QStringLiteral("colsxrows"), QStringLiteral("8x6"));
  const QCommandLineOption dataset(QStringLiteral("dataset"),
                                   QStringLiteral("A folder of sequences to browse."),
                                   QStringLiteral("dir"));
  parser.addOption(dataset);
  parser.addOption(views);
  parser.addOption(board);
  parser.addOption(blend);
  parser.addOption(pour);
  parser.addOption(container);
  parser.addOption(target);
  parser.addOption(initial);
  parser.addOption(after);
  parser.addOption(shot);
  parser.addOption(panel);
  parser.addOption(sequence);
  parser.addOption(frame);
  parser.process(app);
  // Everything from here runs guarded: an error while opening what the command line names is
  // a message and exit status 3, never an abort (and the event loop has Application's guard).
  try {
    // The backends (the simulator; Baxter and the cameras over ROS1) are built here, in app/, and
    // injected: ui/ never builds one itself.
    decant::ui::MainWindow window(decant::app::MakeBackends("decant_gui"));
    QObject::connect(&app, &decant::ui::Application::errorEscaped, &window,
                     &decant::ui::MainWindow::ReportError);
    if (parser.isSet(panel) && !window.ShowPanel(parser.value(panel))) {
      std::fprintf(stderr, "decant: no panel '%s'; panels: %s\n", qPrintable(parser.value(panel)),
                   qPrintable(window.panelNames().join(QStringLiteral(", "))));
      return 2;
    }
    window.show();
    if (parser.isSet(sequence)) {
      if (!window.OpenSequence(parser.value(sequence))) {
        std::fprintf(stderr, "decant: %s\n", qPrintable(window.sequencePanel()->status()->text()));
        if (parser.isSet(shot)) return 3;
      }
      window.sequencePanel()->ShowFrame(parser.value(frame).toInt());
      window.labelsPanel()->ShowFrame(parser.value(frame).toInt());
      if (parser.isSet(panel)) window.ShowPanel(parser.value(panel));
      window.scenePanel()->ShowFrame(parser.value(frame).toInt());
    }
    if (parser.isSet(dataset)) {
      window.ShowPanel(QStringLiteral("dataset"));
      if (!window.datasetPanel()->OpenDataset(parser.value(dataset))) {
        std::fprintf(stderr, "decant: %s\n", qPrintable(window.datasetPanel()->status()->text()));
        if (parser.isSet(shot)) return 3;
      }
    }
    if (parser.isSet(views)) {
      window.ShowPanel(QStringLiteral("calibration"));
      auto* c = window.calibrationPanel();
      c->boardEdit()->setText(parser.value(board));
      if (!c->OpenFolder(parser.value(views)) || !c->Solve()) {
        std::fprintf(stderr, "decant: %s\n", qPrintable(c->status()->text()));
        if (parser.isSet(shot)) return 3;
      }
    }
    // A screenshot of the pour panel is taken mid-pour: with no --pour, the default one.
    const bool pour_shot = parser.isSet(shot) && parser.value(panel) == QLatin1String("pour");
    if (parser.isSet(pour) || pour_shot) {
      window.ShowPanel(QStringLiteral("pour"));
      auto* p = window.pourPanel();
      if (!p->SelectContainer(parser.value(container))) {
        std::fprintf(stderr, "decant: no container '%s'\n", qPrintable(parser.value(container)));
        return 3;
      }
      // Numbers from the command line are checked as the CLI checks them: "nan" pours nothing.
      bool ok_initial = false, ok_target = false;
      const double initial_ml = parser.value(initial).toDouble(&ok_initial);
      const double target_ml = parser.value(target).toDouble(&ok_target);
      if (!ok_initial || !std::isfinite(initial_ml) || initial_ml <= 0.0 || initial_ml > 10000.0) {
        std::fprintf(stderr, "decant: --initial-ml '%s': expected a number in (0, 10000]\n",
                     qPrintable(parser.value(initial)));
        return 2;
      }
      if (!ok_target || !std::isfinite(target_ml) || target_ml <= 0.0 || target_ml > 10000.0) {
        std::fprintf(stderr, "decant: --target-ml '%s': expected a number in (0, 10000]\n",
                     qPrintable(parser.value(target)));
        return 2;
      }
      p->SetInitialMl(initial_ml);
      p->SetTargetMl(target_ml);
      p->thermalBlend()->setValue(parser.value(blend).toInt());
      if (!p->StartPour()) {
        std::fprintf(stderr, "decant: %s\n", qPrintable(p->status()->text()));
        return 3;
      }
      if (parser.isSet(shot)) {
        // Wait (with the event loop running) for the pour to show enough frames, or to end.
        const int frames = parser.value(after).toInt();
        QElapsedTimer clock;
        clock.start();
        while (p->pouring() && p->framesShown() < frames && clock.elapsed() < 300000)
          QApplication::processEvents(QEventLoop::AllEvents, 50);
      }
    }
    if (parser.isSet(shot)) {
      const QString file = parser.value(shot);
      // Let layouts and charts settle (Qt Charts lays its series out after the first paint).
      QElapsedTimer settle;
      settle.start();
      while (settle.elapsed() < 300)
        QApplication::processEvents(QEventLoop::AllEvents, 20);
      const QPixmap pixmap = window.grab();
      if (pixmap.isNull() || !pixmap.save(file)) {
        std::fprintf(stderr, "decant: cannot write screenshot '%s'\n", qPrintable(file));
        return 3;
      }
      std::printf("%s\n", qPrintable(file));
      return 0;
    }
    return app.exec();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "decant: %s\n", e.what());
    return 3;
  }
}
