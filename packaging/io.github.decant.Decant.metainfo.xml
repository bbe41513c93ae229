<?xml version="1.0" encoding="UTF-8"?>
<!-- AppStream metadata for software centres; validated by `appstreamcli validate - -no-net`
     in the suite (tests/packaging). Screenshots are the README's images, served from the
     repository's main branch. -->
<component type="desktop-application">
  <id>io.github.decant.Decant</id>
  <metadata_license>CC0-1.0</metadata_license>
  <name>Decant</name>
  <summary>Pour a chosen amount of liquid with a robot, from what its cameras see</summary>
  <developer_name>The Decant developers</developer_name>
  <description>
    <p>
      Decant re-implements Schenck and Fox, Visual Closed-Loop Control for Pouring Liquids
      (ICRA 2017): a robot tilts a cup over a target container while a hidden Markov model over
      per-pixel liquid detections estimates the volume poured, and a PD controller on that
      estimate steers the wrist.
    </p>
    <p>Its desktop application lets a lab:</p>
    <ul>
      <li>run closed-loop pours on a Baxter robot over ROS1, or in the built-in simulator</li>
      <li>watch the registered colour and thermal images, the detection heatmap and the live volume histogram</li>
      <li>calibrate the cameras from checkerboard views</li>
      <li>browse recorded datasets and correct their liquid labels</li>
      <li>train the colour detector and volume networks and compare their accuracy</li>
    </ul>
  </description>
  <launchable type="desktop-id">io.github.decant.Decant.desktop</launchable>
  <url type="homepage">https://github.com/decant/decant</url>
  <url type="bugtracker">https://github.com/decant/decant/issues</url>
  <categories>
    <category>Science</category>
    <category>Robotics</category>
  </categories>
  <keywords>
    <keyword>robot</keyword>
    <keyword>pouring</keyword>
    <keyword>Baxter</keyword>
    <keyword>thermal</keyword>
    <keyword>labelling</keyword>
  </keywords>
  <screenshots>
    <screenshot type="default">
      <caption>A closed-loop pour in the simulator, with the live volume estimate</caption>
      <image>https://raw.githubusercontent.com/decant/decant/main/docs/images/pour.png</image>
    </screenshot>
    <screenshot>
      <caption>Correcting the liquid labels of a recorded pour</caption>
      <image>https://raw.githubusercontent.com/decant/decant/main/docs/images/labels.png</image>
    </screenshot>
    <screenshot>
      <caption>Thermal-to-colour registration from checkerboard views</caption>
      <image>https://raw.githubusercontent.com/decant/decant/main/docs/images/calibration.png</image>
    </screenshot>
    <screenshot>
      <caption>A recorded dataset in the browser</caption>
      <image>https://raw.githubusercontent.com/decant/decant/main/docs/images/dataset.png</image>
    </screenshot>
  </screenshots>
  <provides>
    <binary>decant</binary>
    <binary>decant-cli</binary>
    <binary>decant-sim-node</binary>
  </provides>
  <content_rating type="oars-1.1"/>
  <releases>
    <release version="0.1.0" date="2026-12-15">
      <description>
        <p>Closed-loop pouring from thermal labels or colour alone, in the simulator or on Baxter.</p>
      </description>
    </release>
  </releases>
</component>
