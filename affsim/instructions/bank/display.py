"""Reasoning questions for Display."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "display": (
        Q("Where should I look on this monitor to watch the movie?",
          "To watch the film, which part of the monitor do I look at?"),
        Q("Which part of the monitor should I wipe to "
          "get rid of fingerprints blurring the picture?",
          "Fingerprints are smudging the picture; what part of the monitor do I clean?"),
        Q("My video call is starting; which part of the monitor shows the other people?",
          "On a video call, where on the monitor do the other people appear?"),
        Q("Where should a robot aim its camera to read the error message on this monitor?",
          "To read the error text, which part of the "
          "monitor should the robot point its camera at?"),
        Q("The picture is too bright at night; which part of the monitor is glaring at me?",
          "At night, what part of the monitor shines too brightly in my eyes?"),
        Q("Which part of the TV should be at eye level to avoid neck strain?",
          "To spare my neck, what part of the TV ought to be at the height of my eyes?"),
        Q("Where would a crack make this monitor useless for watching videos?",
          "Which part of the monitor, if cracked, would ruin watching videos on it?"),
        Q("Which side of the monitor should face away "
          "from the sunny window so I can see the picture?",
          "To see the picture without glare, what part of "
          "the monitor should not face the bright window?"),
        Q("Where on this monitor do the numbers of my spreadsheet show up?",
          "Which part of the monitor shows my spreadsheet figures?"),
        Q("Which part of this display shows the picture?",
          "What part of the display do images appear on?"),
    ),
}
