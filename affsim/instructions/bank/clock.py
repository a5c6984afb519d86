"""Reasoning questions for Clock."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "display": (
        Q("Where do I look on this clock to check if I'm late for the bus?",
          "Checking whether I'll miss the bus, which part of the clock should I read?"),
        Q("Which part of the clock shows the hour and minute hands?",
          "On this clock, where are the hour and minute hands visible?"),
        Q("Where on the wall clock should a robot point its camera to read the time?",
          "To tell the time with its camera, which part "
          "of the wall clock should the robot aim at?"),
        Q("The clock glass is dusty; which part should I wipe so the numbers are readable?",
          "Dust makes the numbers hard to see; what part of the clock needs cleaning?"),
        Q("During an exam, which part of the clock do I glance at from across the room?",
          "Across the exam hall, what part of the clock do students look at to see the time left?"),
        Q("Where are the numbers one to twelve printed on this clock?",
          "Which area of this clock carries the hour figures that run around in a circle?"),
        Q("After a power cut, which part of the clock do I check to see if it needs resetting?",
          "Once the blackout ends, what part of the clock tells me whether the time is wrong?"),
        Q("Which part of the clock should face into the room so everyone can see the time?",
          "Hanging the clock up, what side must point into the room so the time is visible?"),
        Q("My grandmother has poor eyesight; which part of the clock needs big, clear markings?",
          "For someone with weak eyes, what part of the clock should have large, clear figures?"),
        Q("Which part of the clock is used to display the time?",
          "What part of this clock displays the current time?"),
    ),
}
