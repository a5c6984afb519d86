"""Reasoning questions for Earphone."""

from affsim.instructions.types import Question as Q

QUESTIONS = {
    "grasp": (
        Q("Where do I pick up these headphones from the desk without smudging the ear cushions?",
          "To take the headphones off the desk without "
          "touching the ear pads, which part do I hold?"),
        Q("I'm handing my headphones to a friend; which part should I hold them by?",
          "Passing my headset to a friend, what part of it do I keep in my hand?"),
        Q("Where should a robot gripper take these headphones so it doesn't crush the speakers?",
          "To pick up the headphones without squashing "
          "the speakers, where should the gripper hold?"),
        Q("Which part of the headset do I hold to carry it around the studio?",
          "Walking around the studio with the headset, which part of it is in my hand?"),
        Q("The ear cups are sweaty after my workout; where else can I hold these headphones?",
          "After a workout the ear pads are damp; which other part of the headphones can I hold?"),
        Q("Putting the headphones on, which part do I grip with one hand to bring them to my head?",
          "With one hand, where do I take hold of the headphones to put them on my head?"),
        Q("Where do I grab the headset to whip it off when someone talks to me?",
          "When someone speaks to me, which part of the headset do I grab to take it off quickly?"),
        Q("Which arched part of the headphones is easiest to pick them up by?",
          "What curved part of the headphones is simplest to hold when picking them up?"),
        Q("Which part of the headphones should I grasp to adjust how tight they are?",
          "To change how snug the headphones feel, which part do I grasp and adjust?"),
        Q("Where do I grasp the headphones when I take them out of my bag?",
          "Taking the headphones out of my bag, which part do I hold?"),
    ),
    "listen": (
        Q("Which part of the headphones goes over my ears to hear the music?",
          "For the songs to reach me, what bit of the headphones needs to rest over each ear?"),
        Q("Where does the sound come out of these headphones?",
          "From which part of the headphones is the audio played?"),
        Q("On a noisy plane, which part of the headset "
          "blocks engine noise so I can hear the movie?",
          "Flying on a loud plane, which part of the headset "
          "seals my ears so the film's audio is clear?"),
        Q("When a robot puts headphones on someone, which part must line up with their ears?",
          "Which part of the headphones should the robot rest against a person's ears?"),
        Q("The left side is silent; which part of the headphones might be broken?",
          "No sound comes from the left; what part of the headphones could be faulty?"),
        Q("Which part of the headphones should I clean because it touches my ears for hours?",
          "What part of the headphones rests on my ears all day and needs cleaning?"),
        Q("A DJ checks the next track with one ear; which "
          "part of the headphones is against that ear?",
          "Cueing up a track, which part of the headphones does the DJ put to one ear?"),
        Q("To hear a podcast privately on the bus, which part of these headphones goes on my ears?",
          "On the bus, wanting a podcast only I can hear, where do the headphones touch my ears?"),
        Q("Which part of the headphones do I use to listen to music?",
          "What part of the headphones lets me listen to songs?"),
        Q("Where on the headset do I listen to the pilot's instructions?",
          "Which part of the headset brings me the pilot's voice?"),
    ),
}
