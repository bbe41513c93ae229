// decant: the operator and annotation application.
//
//   decant                              opens the main window
//   decant --sequence DIR [--frame N]  opens a recorded sequence
//   decant --screenshot FILE.png [--panel NAME] [--sequence DIR --frame N]
//                                       renders the window offscreen to FILE.png and exits
#include <QApplication>
#include <QCommandLineParser>
#include <QPixmap>
#include <QTimer>
#include <cstdio>

#include "ui/main_window.h"
#include "ui/panels/sequence_panel.h"

int main(int argc, char** argv) {
  // A screenshot needs no display: render offscreen unless the caller chose a platform.
  bool screenshot = false;
  for (int i = 1; i < argc; ++i) {
    if (QByteArray(argv[i]) == "--screenshot" || QByteArray(argv[i]).startsWith("--screenshot="))
      screenshot = true;
  }
  if (screenshot && qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM"))
    qputenv("QT_QPA_PLATFORM", "offscreen");

  QApplication app(argc, argv);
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
                                 QStringLiteral("name"), QStringLiteral("containers"));
  const QCommandLineOption sequence(QStringLiteral("sequence"),
                                    QStringLiteral("A recorded sequence to open."),
                                    QStringLiteral("dir"));
  const QCommandLineOption frame(QStringLiteral("frame"),
                                 QStringLiteral("Frame of --sequence to show."),
                                 QStringLiteral("index"), QStringLiteral("0"));
  parser.addOption(shot);
  parser.addOption(panel);
  parser.addOption(sequence);
  parser.addOption(frame);
  parser.process(app);

  decant::ui::MainWindow window;
  if (!window.ShowPanel(parser.value(panel))) {
    std::fprintf(stderr, "decant: no panel '%s'; panels: %s\n", qPrintable(parser.value(panel)),
                 qPrintable(window.panelNames().join(QStringLiteral(", "))));
    return 2;
  }
  window.show();
  if (parser.isSet(sequence)) {
    if (!window.OpenSequence(parser.value(sequence))) {
      std::fprintf(stderr, "decant: cannot open sequence '%s'\n",
                   qPrintable(parser.value(sequence)));
      if (parser.isSet(shot)) return 3;
    }
    window.sequencePanel()->ShowFrame(parser.value(frame).toInt());
  }
  if (parser.isSet(shot)) {
    const QString file = parser.value(shot);
    QApplication::processEvents();
    const QPixmap pixmap = window.grab();
    if (pixmap.isNull() || !pixmap.save(file)) {
      std::fprintf(stderr, "decant: cannot write screenshot '%s'\n", qPrintable(file));
      return 3;
    }
    std::printf("%s\n", qPrintable(file));
    return 0;
  }
  return app.exec();
}
